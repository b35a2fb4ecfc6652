// The sun's shadow maps: the meshes' depth seen from the sun, one cascade at a time
// (shadow.rs), read by sun_shadow.wgsl.

@group(0) @binding(0) var<uniform> to_light: mat4x4<f32>;

@vertex
fn caster(@location(0) position: vec3<f32>) -> @builtin(position) vec4<f32> {
    return to_light * vec4<f32>(position, 1.0);
}

// The display pass: the march's exposed scene-linear colour through the view transform into
// an 8-bit picture (the editor's viewport).

// (view code, 0, 0, 0)
@group(0) @binding(0) var<uniform> settings: vec4<u32>;
@group(0) @binding(1) var radiance: texture_2d<f32>;
@group(0) @binding(2) var picture: texture_storage_2d<rgba8unorm, write>;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = textureDimensions(radiance);
    if id.x >= size.x || id.y >= size.y {
        return;
    }
    let c = textureLoad(radiance, vec2<i32>(id.xy), 0).xyz;
    textureStore(picture, vec2<i32>(id.xy), display(settings.x, c));
}

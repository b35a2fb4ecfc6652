// How much of the sun's disk a point sees, from the shadow maps of shadow.rs (the CPU's
// shadow ray toward the disk, `Renderer::seen`): the cascade of the point's camera depth,
// the casters' depth searched around it, a percentage-closer filter as wide as the penumbra
// the sun's disk casts from them. The including shader binds `shadow_map`, `shadow_sampler`
// and `shadows`, and `straight` (ground.wgsl's StraightView).

// `ShadowBlock` in `blocks.rs`.
struct Shadows {
    // per cascade: world to the light's clip space
    to_light: array<mat4x4<f32>, CASCADES>,
    // per cascade: the camera depth it covers up to, a texel's width, its depth range (m)
    far_m: vec4<f32>,
    texel_m: vec4<f32>,
    depth_m: vec4<f32>,
    // x: the cascades drawn (0: no shadows)
    count: vec4<u32>,
};

// A spiral of taps over the unit disk (Vogel's), for the search and the filter.
fn tap(k: i32, taps: i32) -> vec2<f32> {
    let r = sqrt((f32(k) + 0.5) / f32(taps));
    let a = f32(k) * 2.39996323;
    return r * vec2<f32>(cos(a), sin(a));
}

// The share of the sun's disk that the point `p` (normal `n`, facing the sun or not) sees
// past the meshes (1 where it faces away: the sun's terms are zero there).
fn sun_seen_at(p: vec3<f32>, n: vec3<f32>) -> f32 {
    // No cascades, or a surface the sun does not light: nothing to shadow.
    if shadows.count.x == 0u || dot(n, straight.sky.light_direction) <= 0.0 {
        return 1.0;
    }
    let z = dot(p - straight.camera.position.xyz, straight.camera.forward.xyz);
    var i = 0;
    while i + 1 < i32(shadows.count.x) && z > shadows.far_m[i] {
        i++;
    }
    let texel_m = shadows.texel_m[i];
    // Lifted off its surface by a texel and a half, so that it does not shadow itself.
    let c = shadows.to_light[i] * vec4<f32>(p + n * (1.5 * texel_m), 1.0);
    let uv = vec2<f32>(0.5 + 0.5 * c.x, 0.5 - 0.5 * c.y);
    if any(uv < vec2<f32>(0.0)) || any(uv > vec2<f32>(1.0)) || c.z > 1.0 {
        return 1.0;
    }
    let depth = c.z - SHADOW_BIAS_M / shadows.depth_m[i];
    // The casters around: their mean depth sets the penumbra's width (the sun's disk seen
    // from the point, spread over the distance to them).
    let search = 4.0 / f32(SHADOW_SIZE);
    var blockers = 0.0;
    var sum = 0.0;
    for (var k = 0; k < 4; k++) {
        let at = vec2<i32>((uv + search * tap(k, 4)) * f32(SHADOW_SIZE));
        let d = textureLoad(shadow_map, clamp(at, vec2<i32>(0), vec2<i32>(SHADOW_SIZE - 1)), i, 0);
        if d < depth {
            blockers += 1.0;
            sum += d;
        }
    }
    if blockers == 0.0 {
        return 1.0;
    }
    let distance_m = (depth - sum / blockers) * shadows.depth_m[i];
    let radius = clamp(distance_m * TAN_SUN_RADIUS / texel_m, 1.0, 8.0) / f32(SHADOW_SIZE);
    var seen = 0.0;
    for (var k = 0; k < 8; k++) {
        seen += textureSampleCompareLevel(shadow_map, shadow_sampler, uv + radius * tap(k, 8), i, depth);
    }
    return seen / 8.0;
}

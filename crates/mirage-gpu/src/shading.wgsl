// The shading functions of sky.wgsl and ground.wgsl at given points, for checking them
// against the CPU renderer's: per point a kind and three arguments, one result.

@group(0) @binding(0) var<uniform> straight: StraightView;
@group(0) @binding(1) var sky_map: texture_2d<f32>;
@group(0) @binding(2) var sky_sampler: sampler;
// Per point: (kind, count, 0, 0), then the arguments a, b, c.
@group(0) @binding(3) var<storage, read> points: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> results: array<vec4<f32>>;

@compute @workgroup_size(64)
fn shade(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= u32(points[0].y) {
        return;
    }
    let kind = u32(points[4u * i].x);
    let a = points[4u * i + 1u].xyz;
    let b = points[4u * i + 2u].xyz;
    let c = points[4u * i + 3u];
    var out = vec3<f32>(0.0);
    switch kind {
        case 0u: { out = sky(straight.sky, normalize(a)); }
        case 1u: { out = lit(a, normalize(b)); }
        case 2u: { out = hazed(a, normalize(b), c.x); }
        case 3u: { out = ground_color(a, normalize(b), c.x); }
        case 5u: { out = vec3<f32>(value_noise(a.x, a.z, b.x, c.x, u32(b.y)), 0.0, 0.0); }
        case 6u: { out = vec3<f32>(fresnel(a.x), schlick_weight(a.x), 0.0); }
        case 7u: { out = vec3<f32>(ggx(a.x, b.x), 0.0, 0.0); }
        case 8u: { out = vec3<f32>(sheen(normalize(a), normalize(b)), 0.0, 0.0); }
        default: { out = display(straight.sky.view, a).xyz; }
    }
    results[i] = vec4<f32>(out, 0.0);
}

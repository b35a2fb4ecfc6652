// The field and the ray step at given points, for checking the shaders against the core:
// per point n − 1 and ∇n, and the change of (x, v) over one RK4 step of `view.step_m`.

// `ProbeView` in `blocks.rs`.
struct View {
    camera: Camera,
    field: Field,
    count: u32,
    step_m: f32,
};

@group(0) @binding(0) var<uniform> view: View;
// Per point: its position relative to the camera, then v (n times the direction).
@group(0) @binding(1) var<storage, read> points: array<vec4<f32>>;
// Per point: (n − 1, ∇n), (Δx, 0), (Δv, 0).
@group(0) @binding(2) var<storage, read_write> results: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read> data: array<vec4<f32>>;

@compute @workgroup_size(64)
fn probe(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= view.count {
        return;
    }
    bump_count = view.field.bumps;
    let x = points[2u * i].xyz;
    let v = points[2u * i + 1u].xyz;
    let step = rk4(x, v, view.step_m);
    results[3u * i] = field(x);
    results[3u * i + 1u] = vec4<f32>(step.dx, 0.0);
    results[3u * i + 2u] = vec4<f32>(step.dv, 0.0);
}

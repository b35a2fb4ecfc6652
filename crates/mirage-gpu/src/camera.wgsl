// The camera both passes look through (the core's `Camera`; `CameraBlock` in `blocks.rs`).

struct Camera {
    position: vec4<f32>,
    forward: vec4<f32>,
    right: vec4<f32>,
    up: vec4<f32>,
    width: f32,
    height: f32,
    focal_px: f32,
    // the longest path (m)
    s_max_m: f32,
};

// The unit direction through pixel coordinates `p` (a pixel's centre at +0.5), as
// `Camera::direction`.
fn pixel_direction(c: Camera, p: vec2<f32>) -> vec3<f32> {
    let f = c.focal_px;
    return normalize(c.forward.xyz + c.right.xyz * ((p.x - 0.5 * c.width) / f) - c.up.xyz * ((p.y - 0.5 * c.height) / f));
}

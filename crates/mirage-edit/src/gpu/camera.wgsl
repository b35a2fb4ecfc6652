// What both passes share, prepended to each shader: the depth the straight view gives sky and
// ground (`SKY_DEPTH_M`), and the camera they look through (the core's `Camera`).
const SKY_DEPTH: f32 = 1.0e10;

struct Camera {
    position: vec4<f32>,
    forward: vec4<f32>,
    right: vec4<f32>,
    up: vec4<f32>,
    // width, height, focal length (px), longest path (m)
    size: vec4<f32>,
};

// The unit direction through pixel coordinates `p` (a pixel's centre at +0.5), as
// `Camera::direction`.
fn pixel_direction(c: Camera, p: vec2<f32>) -> vec3<f32> {
    let f = c.size.z;
    return normalize(c.forward.xyz + c.right.xyz * ((p.x - 0.5 * c.size.x) / f) - c.up.xyz * ((p.y - 0.5 * c.size.y) / f));
}

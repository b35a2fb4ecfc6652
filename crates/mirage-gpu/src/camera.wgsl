// The camera both passes look through (the core's `Camera`; `CameraBlock` in `blocks.rs`).

struct Camera {
    position: vec4<f32>,
    forward: vec4<f32>,
    right: vec4<f32>,
    up: vec4<f32>,
    width: f32,
    height: f32,
    // the focal length in pixel heights
    focal_px: f32,
    // the longest path (m)
    s_max_m: f32,
    // where the lens's axis meets the image (pixels), moved there by the lens shift
    centre_x: f32,
    centre_y: f32,
    // the focal length in pixel widths (focal_px over the pixel aspect)
    focal_x_px: f32,
    pad: f32,
};

// The unit direction through pixel coordinates `p` (a pixel's centre at +0.5), as
// `Camera::direction`.
fn pixel_direction(c: Camera, p: vec2<f32>) -> vec3<f32> {
    return normalize(c.forward.xyz + c.right.xyz * ((p.x - c.centre_x) / c.focal_x_px) - c.up.xyz * ((p.y - c.centre_y) / c.focal_px));
}

// Pixel coordinates (x, y) and depth (z, ≤ 0 behind) of a camera-relative point `q`, as
// `Camera::project`.
fn project_point(c: Camera, q: vec3<f32>) -> vec3<f32> {
    let z = dot(q, c.forward.xyz);
    let w = max(z, 1e-6);
    return vec3<f32>(c.centre_x + c.focal_x_px * dot(q, c.right.xyz) / w, c.centre_y - c.focal_px * dot(q, c.up.xyz) / w, z);
}

// The altitude of point `p` over the ground: `p.y` over the flat Earth (radius 0), else
// (|p − c|² − R²)/(|p − c| + R) for the sphere centred at (0, −R, 0), which f32 can hold to
// the millimetre near the surface.
fn altitude_over(radius: f32, p: vec3<f32>) -> f32 {
    if radius == 0.0 {
        return p.y;
    }
    let above = p.x * p.x + p.z * p.z + p.y * (p.y + 2.0 * radius);
    return above / (length(vec3<f32>(p.x, p.y + radius, p.z)) + radius);
}

// Up at `p`: +y over the flat Earth, else away from the sphere's centre.
fn up_over(radius: f32, p: vec3<f32>) -> vec3<f32> {
    if radius == 0.0 {
        return vec3<f32>(0.0, 1.0, 0.0);
    }
    return normalize(vec3<f32>(p.x, p.y + radius, p.z));
}

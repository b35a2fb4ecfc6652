// The straight view on the GPU, shaded as the CPU renderer shades it (mirage-render's
// `Renderer::shade`, `World::ground_color`, `Sky::lit`): exposed scene-linear colour (half
// floats) and camera-space depth of meshes (SKY_DEPTH for sky and ground, as the march wants
// it). A full-screen pass draws
// sky and ground per pixel (ground.wgsl); the meshes are rasterized over it with reversed
// depth. The materials and their texture sampling are texture.wgsl's.

@group(0) @binding(0) var<uniform> straight: StraightView;
@group(0) @binding(1) var sky_map: texture_2d<f32>;
@group(0) @binding(2) var sky_sampler: sampler;
@group(0) @binding(5) var shadow_map: texture_depth_2d_array;
@group(0) @binding(6) var shadow_sampler: sampler_comparison;
@group(0) @binding(7) var<uniform> shadows: Shadows;


struct Out {
    @location(0) color: vec4<f32>,
    @location(1) depth: f32,
};

// How far along the unit `d` the camera's straight ray meets the ground, or −1 where it does
// not (as the CPU renderer's `ground_distance`).
fn ground_distance(d: vec3<f32>) -> f32 {
    let o = straight.camera.position.xyz;
    let r = straight.radius_m;
    if r == 0.0 {
        if d.y < 0.0 {
            return -o.y / d.y;
        }
        return -1.0;
    }
    let oc = vec3<f32>(o.x, o.y + r, o.z);
    let b = dot(oc, d);
    let q = altitude_over(r, o) * (length(oc) + r);
    let disc = b * b - q;
    if b >= 0.0 || disc < 0.0 {
        return -1.0;
    }
    return q / (-b + sqrt(disc));
}

@vertex
fn background_vertex(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let xy = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u)) * 2.0 - 1.0;
    return vec4<f32>(xy, 0.0, 1.0);
}

// Sky or ground for each pixel's straight ray (through the pixel's centre, as the CPU's).
@fragment
fn background(@builtin(position) pixel: vec4<f32>) -> Out {
    let d = pixel_direction(straight.camera, pixel.xy);
    let t = ground_distance(d);
    if straight.ground != GROUND_NONE && t >= 0.0 {
        // The flat Earth's plane reaches the horizon (the CPU's `Renderer::trace`).
        if t < straight.camera.s_max_m || straight.radius_m == 0.0 {
            let p = straight.camera.position.xyz + d * t;
            sun_seen = sun_seen_at(p, vec3<f32>(0.0, 1.0, 0.0));
            return Out(ground_seen(p, d, t), SKY_DEPTH);
        }
    }
    return Out(radiance_out(sky(straight.sky, d)), SKY_DEPTH);
}

struct Vertex {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) material: u32,
};

struct Varying {
    @builtin(position) clip: vec4<f32>,
    // camera-relative position
    @location(0) q: vec3<f32>,
    @location(1) @interpolate(flat) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) @interpolate(flat) material: u32,
};

const NEAR: f32 = 0.01;

@vertex
fn mesh_vertex(v: Vertex) -> Varying {
    let q = v.position - straight.camera.position.xyz;
    let c = straight.camera;
    let z = dot(q, c.forward.xyz);
    // Pixel (x, y) = centre + focal · (right, −up)/z, to clip space with w = z; reversed
    // depth (near/z) keeps precision over kilometres.
    let clip = vec4<f32>((2.0 * c.focal_x_px * dot(q, c.right.xyz) + (2.0 * c.centre_x - c.width) * z) / c.width, (2.0 * c.focal_px * dot(q, c.up.xyz) + (c.height - 2.0 * c.centre_y) * z) / c.height, NEAR, z);
    return Varying(clip, q, v.normal, v.uv, v.material);
}

// Whether a mesh fragment lies behind the ground along its straight ray (past the horizon
// of a round Earth, or under the surface).
fn behind_ground(in: Varying) -> bool {
    let t = ground_distance(normalize(in.q));
    return straight.ground != GROUND_NONE && t >= 0.0 && t < length(in.q);
}

fn shaded(in: Varying) -> Out {
    let m = materials[in.material & ~NO_UV];
    var albedo = m.color.xyz;
    if m.texture.w == 1u && (in.material & NO_UV) == 0u {
        albedo *= sample(m, in.uv);
    }
    let incoming = normalize(in.q);
    var n = in.normal;
    if dot(n, incoming) > 0.0 {
        n = -n;
    }
    sun_seen = sun_seen_at(straight.camera.position.xyz + in.q, n);
    let c = hazed(surface(albedo, m.color.w, m.params.x, n, incoming), incoming, length(in.q));
    return Out(radiance_out(c), dot(in.q, straight.camera.forward.xyz));
}

// The straight view: behind the ground the background pass's ground shows, as on the CPU.
@fragment
fn mesh(in: Varying) -> Out {
    if behind_ground(in) {
        discard;
    }
    return shaded(in);
}

// The hidden layer: only what the ground hides along the straight ray — a hull beyond a
// round Earth's horizon, which a looming ray bent over the curvature still meets.
@fragment
fn mesh_hidden(in: Varying) -> Out {
    if !behind_ground(in) {
        discard;
    }
    return shaded(in);
}

// `World::surface_color` (without normal maps, which only the CPU renderer reads).
fn surface(albedo: vec3<f32>, roughness: f32, metallic_in: f32, n: vec3<f32>, incoming: vec3<f32>) -> vec3<f32> {
    if roughness >= 1.0 {
        return lit(albedo, n);
    }
    let metallic = clamp(metallic_in, 0.0, 1.0);
    let r0 = max(roughness, 0.03);
    let alpha = r0 * r0;
    let f0 = vec3<f32>(0.04) + (albedo - vec3<f32>(0.04)) * metallic;
    let v = -incoming;
    let diffuse = lit(albedo * (1.0 - metallic), n);
    let reflected = normalize(incoming - n * (2.0 * dot(incoming, n)));
    let mirror = sky_without_sun(straight.sky, reflected);
    let blur = lit(vec3<f32>(1.0), n);
    let r = clamp(roughness, 0.0, 1.0);
    let fv = f0 + (vec3<f32>(1.0) - f0) * schlick_weight(dot(v, n));
    var c = diffuse + fv * (mirror * (1.0 - r) + blur * r);
    if straight.environment == 0u && dot(n, straight.sky.light_direction) > 0.0 {
        let h = normalize(straight.sky.light_direction + v);
        let fh = f0 + (vec3<f32>(1.0) - f0) * schlick_weight(dot(h, v));
        let g = ggx(dot(h, n), alpha) * SUN_SOLID_ANGLE / (4.0 * max(dot(v, n), 0.05));
        c += straight.sky.sun_mean.xyz * fh * (g * sun_seen);
    }
    return c;
}

// The straight view on the GPU, shaded as the CPU renderer shades it (mirage-render's
// `Renderer::shade`, `World::ground_color`, `Sky::lit`): sRGB colour and camera-space depth
// of meshes (SKY_DEPTH for sky and ground, as the march wants it). A full-screen pass draws
// sky and ground per pixel; the meshes are rasterized over it with reversed depth.

// `StraightBlock` in `blocks.rs`.
struct View {
    camera: Camera,
    // the sun and the moon (sky.wgsl)
    sky: Sky,
    // the plain ground's colour, and the haze distance (m)
    plain_color: vec3<f32>,
    haze_m: f32,
    // a GROUND_* code
    ground: u32,
    // the sphere's radius (m), 0 for the flat Earth
    radius_m: f32,
    // 1 where an environment map lights the scene through `sh`
    environment: u32,
    // the time the waves are at (s)
    time_s: f32,
    // its cosine-convolved spherical harmonics (background::irradiance_sh)
    sh: array<vec4<f32>, 9>,
    // the water's waves (ocean::Wave): wave vector (x, z), amplitude (m), phase
    waves: array<vec4<f32>, WAVES>,
};

struct Material {
    // base colour (xyz), roughness (w)
    color: vec4<f32>,
    // first texel in `texels`, width, height, has a texture (0/1)
    texture: vec4<u32>,
    // metallic (x)
    params: vec4<f32>,
};

@group(0) @binding(0) var<uniform> view: View;
@group(0) @binding(1) var sky_map: texture_2d<f32>;
@group(0) @binding(2) var sky_sampler: sampler;
@group(0) @binding(3) var<storage, read> materials: array<Material>;
// Linear RGB texels as two packed f16 pairs (rg, b0).
@group(0) @binding(4) var<storage, read> texels: array<vec2<u32>>;


struct Out {
    @location(0) color: vec4<f32>,
    @location(1) depth: f32,
};

// A diffuse surface, as the CPU's `World::lit`: the environment's irradiance (the nine
// harmonics of `background::sh_basis`), else the analytic sun and sky.
fn lit(albedo: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    if view.environment == 1u {
        let y = array<f32, 9>(
            0.282095,
            0.488603 * n.y,
            0.488603 * n.z,
            0.488603 * n.x,
            1.092548 * n.x * n.y,
            1.092548 * n.y * n.z,
            0.315392 * (3.0 * n.z * n.z - 1.0),
            1.092548 * n.x * n.z,
            0.546274 * (n.x * n.x - n.y * n.y),
        );
        var e = vec3<f32>(0.0);
        for (var k = 0; k < 9; k++) {
            e += view.sh[k].xyz * y[k];
        }
        return albedo * max(e, vec3<f32>(0.0)) / PI;
    }
    let sun = max(dot(n, view.sky.sun_direction), 0.0) * sqrt(max(view.sky.sun_direction.y, 0.0));
    return albedo * (0.35 + 0.9 * sun);
}

// Aerial perspective over `length` metres toward `incoming`.
fn hazed(color: vec3<f32>, incoming: vec3<f32>, length: f32) -> vec3<f32> {
    let haze = 1.0 - exp(-length / view.haze_m);
    let horizon = sky(view.sky, normalize(vec3<f32>(incoming.x, 0.02, incoming.z)));
    return color * (1.0 - haze) + horizon * haze;
}


// The lattice hash of `materials::lattice_hash`, in the same 32-bit arithmetic.
fn lattice_hash(i: i32, j: i32, seed: u32) -> f32 {
    var h = (bitcast<u32>(i) * 0x8da6b343u) ^ (bitcast<u32>(j) * 0xd8163841u) ^ (seed * 0xcb1ab31fu);
    h ^= h >> 16u;
    h *= 0x7feb352du;
    h ^= h >> 15u;
    h *= 0x846ca68bu;
    h ^= h >> 16u;
    return f32(h >> 8u) / 16777216.0;
}

// `materials::value_noise`: faded to ½ as the footprint passes the cell.
fn value_noise(x: f32, z: f32, cell: f32, footprint: f32, seed: u32) -> f32 {
    let resolved = detail(cell, footprint);
    if resolved == 0.0 {
        return 0.5;
    }
    let u = x / cell;
    let v = z / cell;
    let i = floor(u);
    let j = floor(v);
    let fx = smoothstep(0.0, 1.0, u - i);
    let fz = smoothstep(0.0, 1.0, v - j);
    let ii = i32(i);
    let jj = i32(j);
    let a = lattice_hash(ii, jj, seed);
    let b = lattice_hash(ii + 1, jj, seed);
    let c = lattice_hash(ii, jj + 1, seed);
    let d = lattice_hash(ii + 1, jj + 1, seed);
    let top = a + (b - a) * fx;
    let bottom = c + (d - c) * fx;
    return 0.5 + (top + (bottom - top) * fz - 0.5) * resolved;
}

// `materials::road_albedo`.
fn road_albedo(x: f32, z: f32, footprint: f32) -> vec3<f32> {
    let ax = abs(x);
    if ax < 0.08 && z - 12.0 * floor(z / 12.0) < 4.0 {
        return PAINT;
    }
    if ax < 3.5 {
        let stones = 0.7 + 0.6 * value_noise(x, z, AGGREGATE_M, footprint, 1u);
        let wear = 0.85 + 0.3 * value_noise(x, z, WEAR_M, footprint, 2u);
        return ASPHALT * stones * wear;
    }
    let wander = 3.0 * value_noise(x, z, 0.5, footprint, 3u);
    let ripple = sin(2.0 * PI * z / RIPPLE_M + wander);
    let fade = detail(RIPPLE_M, footprint);
    let grain = 0.85 + 0.3 * value_noise(x, z, GRAIN_M, footprint, 4u);
    return SAND * (1.0 + 0.08 * ripple * fade) * grain;
}

// `materials::sheen`: a level GGX asphalt's share of the sun toward the viewer.
fn sheen(incoming: vec3<f32>, sun: vec3<f32>) -> f32 {
    let v = -incoming;
    if v.y <= 0.0 || sun.y <= 0.0 {
        return 0.0;
    }
    let h = normalize(sun + v);
    let f = ASPHALT_F0 + (1.0 - ASPHALT_F0) * schlick_weight(dot(h, v));
    return f * ggx(h.y, ASPHALT_ALPHA) * SUN_SOLID_ANGLE / (4.0 * max(v.y, 0.02));
}

// `materials::detail`: the share of a pattern of `cell` metres a footprint resolves.
fn detail(cell: f32, footprint: f32) -> f32 {
    return clamp(2.0 - footprint / cell, 0.0, 1.0);
}

// `materials::schlick_weight`: (1 − cos)⁵.
fn schlick_weight(cos: f32) -> f32 {
    return pow(1.0 - clamp(cos, 0.0, 1.0), 5.0);
}

// `materials::ggx`: GGX's normal distribution at `cos` of the half vector's angle.
fn ggx(cos: f32, alpha: f32) -> f32 {
    let a2 = alpha * alpha;
    let dd = cos * cos * (a2 - 1.0) + 1.0;
    return a2 / (PI * dd * dd);
}

// Schlick's Fresnel reflectance of water (ocean::fresnel).
fn fresnel(cos: f32) -> f32 {
    return WATER_F0 + (1.0 - WATER_F0) * schlick_weight(cos);
}

// The sea as the CPU's `World::ground_color` draws it (crate `ocean`): the waves longer than
// the footprint tilt the mirror, the shorter ones spread the sun's glitter.
fn water(p: vec3<f32>, incoming: vec3<f32>, footprint: f32) -> vec3<f32> {
    var dx = 0.0;
    var dz = 0.0;
    var unresolved = 0.0;
    for (var i = 0; i < WAVES; i++) {
        let w = view.waves[i];
        let k = length(w.xy);
        let slope = w.z * k;
        let resolved = clamp(2.0 * PI / k / max(footprint, 1e-6) - 1.0, 0.0, 1.0);
        let s = sin(w.x * p.x + w.y * p.z - sqrt(GRAVITY * k) * view.time_s + w.w);
        dx -= resolved * w.z * w.x * s;
        dz -= resolved * w.z * w.y * s;
        unresolved += (1.0 - resolved * resolved) * 0.5 * slope * slope;
    }
    let n = normalize(vec3<f32>(-dx, 1.0, -dz));
    let f = fresnel(-dot(incoming, n));
    var reflected = incoming - n * (2.0 * dot(incoming, n));
    reflected.y = max(reflected.y, 0.01);
    reflected = normalize(reflected);
    let deep = lit(WATER_ALBEDO, vec3<f32>(0.0, 1.0, 0.0));
    var glint = vec3<f32>(0.0);
    if view.environment == 0u {
        // Cox and Munk's glitter (ocean::glitter).
        let v = -incoming;
        let sun = view.sky.sun_direction;
        let h = normalize(sun + v);
        let cos_b = dot(h, n);
        let cos_v = dot(v, n);
        if cos_b > 0.0 && cos_v > 0.0 && dot(sun, n) > 0.0 {
            let variance = max(unresolved, 1e-4);
            let tan2 = (1.0 - cos_b * cos_b) / (cos_b * cos_b);
            let density = exp(-tan2 / (2.0 * variance)) / (2.0 * PI * variance);
            let g = fresnel(dot(h, v)) * density * SUN_SOLID_ANGLE / (4.0 * cos_v * pow(cos_b, 4.0));
            glint = sky(view.sky, sun) * g;
        }
    }
    return deep * (1.0 - f) + sky_without_sun(view.sky, reflected) * f + glint;
}

fn ground_color(p: vec3<f32>, incoming: vec3<f32>, footprint: f32) -> vec3<f32> {
    switch view.ground {
        case GROUND_ROAD: {
            let c = lit(road_albedo(p.x, p.z, footprint), vec3<f32>(0.0, 1.0, 0.0));
            if abs(p.x) >= 3.5 || view.environment == 1u {
                return c;
            }
            return c + sky(view.sky, view.sky.sun_direction) * sheen(incoming, view.sky.sun_direction);
        }
        case GROUND_WATER: {
            return water(p, incoming, footprint);
        }
        default: {
            return lit(view.plain_color, vec3<f32>(0.0, 1.0, 0.0));
        }
    }
}

// How far along the unit `d` the camera's straight ray meets the ground, or −1 where it does
// not (as the CPU renderer's `ground_distance`).
fn ground_distance(d: vec3<f32>) -> f32 {
    let o = view.camera.position.xyz;
    let r = view.radius_m;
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
    let d = pixel_direction(view.camera, pixel.xy);
    let t = ground_distance(d);
    if view.ground != GROUND_NONE && t >= 0.0 {
        if t < view.camera.s_max_m {
            let p = view.camera.position.xyz + d * t;
            // A pixel's footprint on the ground, drawn out along the view at grazing.
            let footprint = t / view.camera.focal_px / max(-d.y, 0.01);
            return Out(srgb(hazed(ground_color(p, d, footprint), d, t)), SKY_DEPTH);
        }
    }
    return Out(srgb(sky(view.sky, d)), SKY_DEPTH);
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
    let q = v.position - view.camera.position.xyz;
    let z = dot(q, view.camera.forward.xyz);
    let k = 2.0 * view.camera.focal_px;
    // Reversed depth (near/z) keeps precision over kilometres.
    let clip = vec4<f32>(k * dot(q, view.camera.right.xyz) / view.camera.width, k * dot(q, view.camera.up.xyz) / view.camera.height, NEAR, z);
    return Varying(clip, q, v.normal, v.uv, v.material);
}

fn texel(m: Material, i: i32, j: i32) -> vec3<f32> {
    let w = i32(m.texture.y);
    let h = i32(m.texture.z);
    let x = ((i % w) + w) % w;
    let y = ((j % h) + h) % h;
    let t = texels[m.texture.x + u32(y * w + x)];
    return vec3<f32>(unpack2x16float(t.x), unpack2x16float(t.y).x);
}

// Bilinear with wrapping, as `mirage_render::mesh::Texture::sample`.
fn sample(m: Material, uv: vec2<f32>) -> vec3<f32> {
    let st = (uv - floor(uv)) * vec2<f32>(f32(m.texture.y), f32(m.texture.z)) - 0.5;
    let s0 = floor(st);
    let fr = st - s0;
    let i = i32(s0.x);
    let j = i32(s0.y);
    let top = mix(texel(m, i, j), texel(m, i + 1, j), fr.x);
    let bottom = mix(texel(m, i, j + 1), texel(m, i + 1, j + 1), fr.x);
    return mix(top, bottom, fr.y);
}

// Whether a mesh fragment lies behind the ground along its straight ray (past the horizon
// of a round Earth, or under the surface).
fn behind_ground(in: Varying) -> bool {
    let t = ground_distance(normalize(in.q));
    return view.ground != GROUND_NONE && t >= 0.0 && t < length(in.q);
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
    let c = hazed(surface(albedo, m.color.w, m.params.x, n, incoming), incoming, length(in.q));
    return Out(srgb(c), dot(in.q, view.camera.forward.xyz));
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
    let mirror = sky_without_sun(view.sky, reflected);
    let blur = lit(vec3<f32>(1.0), n);
    let r = clamp(roughness, 0.0, 1.0);
    let fv = f0 + (vec3<f32>(1.0) - f0) * schlick_weight(dot(v, n));
    var c = diffuse + fv * (mirror * (1.0 - r) + blur * r);
    if view.environment == 0u && dot(n, view.sky.sun_direction) > 0.0 {
        let h = normalize(view.sky.sun_direction + v);
        let fh = f0 + (vec3<f32>(1.0) - f0) * schlick_weight(dot(h, v));
        let g = ggx(dot(h, n), alpha) * SUN_SOLID_ANGLE / (4.0 * max(dot(v, n), 0.05));
        c += sky(view.sky, view.sky.sun_direction) * fh * g;
    }
    return c;
}

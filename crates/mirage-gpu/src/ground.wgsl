// The ground as the CPU renderer shades it (mirage-render's `World::ground_color`,
// `World::lit`, the haze of `Renderer::shaded`), for the straight view (its background) and
// for the march (where a curved ray meets the ground, seen along its own final direction).
// The including shader binds `straight` (a `StraightView`) and includes sky.wgsl.

// `StraightBlock` in `blocks.rs`.
struct StraightView {
    camera: Camera,
    // the sun and the moon (sky.wgsl)
    sky: Sky,
    // the plain ground's colour and a GROUND_* code
    plain_color: vec3<f32>,
    ground: u32,
    // the sphere's radius (m), 0 for the flat Earth
    radius_m: f32,
    // 1 where an environment map lights the scene (and holds its own sun)
    environment: u32,
    // the time the waves are at (s)
    time_s: f32,
    pad: u32,
    // the light's cosine-convolved spherical harmonics (World::sh), exposed
    sh: array<vec4<f32>, 9>,
    // the water's waves (ocean::Wave): wave vector (x, z), amplitude (m), phase
    waves: array<vec4<f32>, WAVES>,
    // atmosphere::Haze::rows: per node the transmittance, then the Rayleigh, Mie and
    // multiple in-scattering (exposed)
    haze: array<array<vec4<f32>, 4>, HAZE_NODES>,
};

// How much of the sun's disk the point being shaded sees (sun_shadow.wgsl's `sun_seen_at`,
// set by the straight view and the march before they shade a point; 1 for the probes).
var<private> sun_seen: f32 = 1.0;

// A diffuse surface, as the CPU's `World::lit_seeing`, in the sun's shadow as `sun_seen`
// has it.
fn lit(albedo: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    return lit_seeing(albedo, n, sun_seen);
}

// A diffuse surface that sees `sun` of the sun's disk: the light's irradiance (the nine
// harmonics of `background::sh_basis`) and the direct sun.
fn lit_seeing(albedo: vec3<f32>, n: vec3<f32>, sun: f32) -> vec3<f32> {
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
        e += straight.sh[k].xyz * y[k];
    }
    e = max(e, vec3<f32>(0.0));
    if straight.environment == 0u {
        e += straight.sky.sun_irradiance.xyz * (sun * max(dot(n, straight.sky.light_direction), 0.0));
    }
    return albedo * e / PI;
}

// Rayleigh's and Henyey–Greenstein's phase functions (atmosphere::rayleigh_phase, mie_phase).
fn rayleigh_phase(c: f32) -> f32 {
    return 3.0 / (16.0 * PI) * (1.0 + c * c);
}

fn mie_phase(c: f32) -> f32 {
    let g2 = MIE_G * MIE_G;
    return (1.0 - g2) / (4.0 * PI * pow(1.0 + g2 - 2.0 * MIE_G * c, 1.5));
}

// Aerial perspective over `length` metres toward `incoming` (World::hazed, Haze::apply).
fn hazed(color: vec3<f32>, incoming: vec3<f32>, length: f32) -> vec3<f32> {
    let x = min(sqrt(max(length / HAZE_REACH_M, 0.0)) * f32(HAZE_NODES - 1), f32(HAZE_NODES - 1));
    let k = min(i32(x), HAZE_NODES - 2);
    let f = x - f32(k);
    let a = straight.haze[k];
    let b = straight.haze[k + 1];
    let through = mix(a[0].xyz, b[0].xyz, f);
    let cos_sun = dot(incoming, straight.sky.light_direction);
    let scattered = mix(a[1].xyz, b[1].xyz, f) * rayleigh_phase(cos_sun)
        + mix(a[2].xyz, b[2].xyz, f) * mie_phase(cos_sun)
        + mix(a[3].xyz, b[3].xyz, f);
    if straight.environment == 1u {
        // The map's horizon fills in what the air takes (World::hazed).
        let t = through;
        let horizon = sky_without_sun(straight.sky, normalize(vec3<f32>(incoming.x, 0.0, incoming.z)));
        return color * t + horizon * (vec3<f32>(1.0) - t);
    }
    return color * through + scattered;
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

// `materials::asphalt_albedo`.
fn asphalt_albedo(x: f32, z: f32, footprint: f32) -> vec3<f32> {
    let stones = 0.7 + 0.6 * value_noise(x, z, AGGREGATE_M, footprint, 1u);
    let wear = 0.85 + 0.3 * value_noise(x, z, WEAR_M, footprint, 2u);
    return ASPHALT * stones * wear;
}

// `materials::sand_albedo`.
fn sand_albedo(x: f32, z: f32, footprint: f32) -> vec3<f32> {
    let wander = 3.0 * value_noise(x, z, 0.5, footprint, 3u);
    let ripple = sin(2.0 * PI * z / RIPPLE_M + wander);
    let fade = detail(RIPPLE_M, footprint);
    let grain = 0.85 + 0.3 * value_noise(x, z, GRAIN_M, footprint, 4u);
    return SAND * (1.0 + 0.08 * ripple * fade) * grain;
}

// `materials::grass_albedo`.
fn grass_albedo(x: f32, z: f32, footprint: f32) -> vec3<f32> {
    let dry = DRY_SHARE * value_noise(x, z, CLUMP_M, footprint, 5u);
    let blades = 0.6 + 0.8 * value_noise(x, z, BLADE_M, footprint, 6u);
    return mix(GRASS, DRY_GRASS, dry) * blades;
}

// `materials::road_albedo`.
fn road_albedo(x: f32, z: f32, footprint: f32) -> vec3<f32> {
    let ax = abs(x);
    if ax < 0.08 && z - 12.0 * floor(z / 12.0) < 4.0 {
        return PAINT;
    }
    if ax < ROAD_HALF_WIDTH_M {
        return asphalt_albedo(x, z, footprint);
    }
    return sand_albedo(x, z, footprint);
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
// four footprints tilt the mirror, the shorter ones spread the sun's glitter and blur the sky
// it reflects (ocean::filtered_normals).
fn water(p: vec3<f32>, incoming: vec3<f32>, footprint: f32) -> vec3<f32> {
    var dx = 0.0;
    var dz = 0.0;
    var unresolved = 0.0;
    for (var i = 0; i < WAVES; i++) {
        let w = straight.waves[i];
        let k = length(w.xy);
        let slope = w.z * k;
        let resolved = clamp(4.0 * PI / k / max(footprint, 1e-6) / FILTER_FOOTPRINTS - 1.0, 0.0, 1.0);
        let s = sin(w.x * p.x + w.y * p.z - sqrt(GRAVITY * k) * straight.time_s + w.w);
        dx -= resolved * w.z * w.x * s;
        dz -= resolved * w.z * w.y * s;
        unresolved += (1.0 - resolved * resolved) * 0.5 * slope * slope;
    }
    let n = normalize(vec3<f32>(-dx, 1.0, -dz));
    // The deep water's colour takes the whole light, as the CPU's `deep_water`.
    let deep = lit_seeing(WATER_ALBEDO, vec3<f32>(0.0, 1.0, 0.0), 1.0);
    let s = sqrt(0.5 * max(unresolved, 0.0));
    var mirror = vec3<f32>(0.0);
    for (var t = 0; t < 4; t++) {
        let a = select(-1.0, 1.0, t < 2);
        let b = select(-1.0, 1.0, t % 2 == 0);
        let m = normalize(vec3<f32>(-(dx + a * s), 1.0, -(dz + b * s)));
        let f = fresnel(-dot(incoming, m));
        var reflected = incoming - m * (2.0 * dot(incoming, m));
        reflected.y = max(reflected.y, MIN_REFLECTED_Y);
        mirror += 0.25 * (deep * (1.0 - f) + sky_without_sun(straight.sky, normalize(reflected)) * f);
    }
    var glint = vec3<f32>(0.0);
    if straight.environment == 0u {
        // Cox and Munk's glitter over the level surface, its lobe about the resolved
        // slope (ocean::glitter).
        let v = -incoming;
        let sun = straight.sky.light_direction;
        let h = normalize(sun + v);
        if h.y > 0.0 && v.y > 0.0 && sun.y > 0.0 {
            let variance = max(unresolved, 1e-4);
            let d = vec2<f32>(-h.x / h.y - dx, -h.z / h.y - dz);
            let density = exp(-dot(d, d) / (2.0 * variance)) / (2.0 * PI * variance);
            let g = fresnel(dot(h, v)) * density * SUN_SOLID_ANGLE / (4.0 * v.y * pow(h.y, 4.0));
            glint = straight.sky.sun_mean.xyz * (g * sun_seen);
        }
    }
    return mirror + glint;
}

// A lit ground colour `c` with the asphalt's sheen of the analytic sun where `asphalt`
// (`World::ground_color`; a map's sun is in its light).
fn with_sheen(c: vec3<f32>, incoming: vec3<f32>, asphalt: bool) -> vec3<f32> {
    if !asphalt || straight.environment == 1u {
        return c;
    }
    return c + straight.sky.sun_mean.xyz * (sun_seen * sheen(incoming, straight.sky.light_direction));
}

fn ground_color(p: vec3<f32>, incoming: vec3<f32>, footprint: f32) -> vec3<f32> {
    switch straight.ground {
        case GROUND_ROAD: {
            return with_sheen(lit(road_albedo(p.x, p.z, footprint), vec3<f32>(0.0, 1.0, 0.0)), incoming, abs(p.x) < ROAD_HALF_WIDTH_M);
        }
        case GROUND_ASPHALT: {
            return with_sheen(lit(straight.plain_color * asphalt_albedo(p.x, p.z, footprint), vec3<f32>(0.0, 1.0, 0.0)), incoming, true);
        }
        case GROUND_SAND: {
            return lit(straight.plain_color * sand_albedo(p.x, p.z, footprint), vec3<f32>(0.0, 1.0, 0.0));
        }
        case GROUND_GRASS: {
            return lit(straight.plain_color * grass_albedo(p.x, p.z, footprint), vec3<f32>(0.0, 1.0, 0.0));
        }
        case GROUND_WATER: {
            return water(p, incoming, footprint);
        }
        default: {
            return lit(straight.plain_color, vec3<f32>(0.0, 1.0, 0.0));
        }
    }
}

// The ground at `p` as a pixel sees it, `length_m` along the ray that arrives along the unit
// `incoming` (as the CPU's `Renderer::shaded`): shaded and hazed. A pixel's footprint
// there is drawn out along the view at grazing.
fn ground_seen(p: vec3<f32>, incoming: vec3<f32>, length_m: f32) -> vec4<f32> {
    let footprint = length_m / straight.camera.focal_px / max(-incoming.y, MIN_GRAZING_SIN);
    return radiance_out(hazed(ground_color(p, incoming, footprint), incoming, length_m));
}

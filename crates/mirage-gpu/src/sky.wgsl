// The sky as the CPU's `World::radiance` draws it, for the straight view (its background,
// what the water mirrors) and for the march (where a curved ray leaves the scene): the
// tabulated sky and the sun and moon disks, every radiance already exposed; and the view
// transforms of mirage-render's `view`. The including shader binds `sky_map` and
// `sky_sampler`.

// `SkyBlock` in `blocks.rs`.
struct Sky {
    // toward the sun, and the cosine of the sun disk's radius (above 1: no disk)
    sun_direction: vec3<f32>,
    sun_cos_radius: f32,
    // toward the moon, and the cosine of its radius (above 1: no moon)
    moon_direction: vec3<f32>,
    moon_cos_radius: f32,
    moon_radiance: vec3<f32>,
    // a VIEW_* code
    view: u32,
    // the direction the sun's light arrives from at the ground (bent by the field)
    light_direction: vec3<f32>,
    pad: u32,
    // the sun's direct irradiance on a surface facing it, and its disk's mean radiance
    sun_irradiance: vec4<f32>,
    sun_mean: vec4<f32>,
    // the disk's radiance at its centre by √sin(elevation) (sky::Daylight::sun_disk)
    sun_disk: array<vec4<f32>, SUN_TABLE>,
};

// The sky toward a unit direction: the tabulated sky (longitude, latitude), the sun and the
// moon (as the CPU's `World::radiance`).
fn sky(s: Sky, d: vec3<f32>) -> vec3<f32> {
    let c = dot(d, s.sun_direction);
    if c > s.sun_cos_radius {
        // Limb darkening, as the CPU's `sun_disk`.
        let t = acos(min(c, 1.0)) / acos(s.sun_cos_radius);
        let mu = sqrt(max(1.0 - t * t, 0.0));
        // Seen through the air along `d`, as the CPU's `Daylight::sun_radiance`.
        let x = sqrt(clamp(d.y, 0.0, 1.0)) * f32(SUN_TABLE - 1);
        let k = min(i32(x), SUN_TABLE - 2);
        let f = x - f32(k);
        let centre = mix(s.sun_disk[k].xyz, s.sun_disk[k + 1].xyz, f);
        return centre * (1.0 - LIMB_DARKENING * (1.0 - mu));
    }
    return sky_without_sun(s, d);
}

// The moon, else the tabulated background, toward `d`: what the water mirrors (its sun is
// the glitter).
fn sky_without_sun(s: Sky, d: vec3<f32>) -> vec3<f32> {
    if dot(d, s.moon_direction) > s.moon_cos_radius {
        return s.moon_radiance;
    }
    let uv = vec2<f32>(atan2(d.x, d.z) / (2.0 * PI) + 0.5, 0.5 - asin(clamp(d.y, -1.0, 1.0)) / PI);
    return textureSampleLevel(sky_map, sky_sampler, uv, 0.0).xyz;
}

// `view::agx_curve`: the tunable sigmoid through the fulcrum.
fn agx_curve(x: vec3<f32>) -> vec3<f32> {
    let w = select(vec3<f32>(AGX_SHOULDER), vec3<f32>(AGX_TOE), x < vec3<f32>(AGX_X0));
    let d = AGX_SLOPE * (x - vec3<f32>(AGX_X0));
    return AGX_Y0 + d / pow(1.0 + pow(abs(d / w), vec3<f32>(AGX_POWER)), vec3<f32>(1.0 / AGX_POWER));
}

// `view::agx`: display values in [0, 1].
fn agx(c: vec3<f32>) -> vec3<f32> {
    let inset = AGX_INSET * max(c, vec3<f32>(2e-10));
    let range = AGX_MAX_STOPS - AGX_MIN_STOPS;
    let x = clamp((log2(max(inset, vec3<f32>(1e-10)) / MID_GREY) - AGX_MIN_STOPS) / range, vec3<f32>(0.0), vec3<f32>(1.0));
    let curved = pow(max(agx_curve(x), vec3<f32>(0.0)), vec3<f32>(2.4));
    return pow(clamp(AGX_OUTSET * curved, vec3<f32>(0.0), vec3<f32>(1.0)), vec3<f32>(1.0 / 2.4));
}

// The sRGB transfer function (`view::srgb_encode`).
fn srgb_encode(c: vec3<f32>) -> vec3<f32> {
    let x = clamp(c, vec3<f32>(0.0), vec3<f32>(1.0));
    return select(1.055 * pow(x, vec3<f32>(1.0 / 2.4)) - 0.055, 12.92 * x, x <= vec3<f32>(0.0031308));
}

// An exposed scene-linear colour through the view transform (`view::display`), opaque.
fn display(view: u32, c: vec3<f32>) -> vec4<f32> {
    if view == VIEW_STANDARD {
        return vec4<f32>(srgb_encode(c), 1.0);
    }
    return vec4<f32>(agx(c), 1.0);
}

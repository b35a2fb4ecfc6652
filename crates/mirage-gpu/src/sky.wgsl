// The sky as the CPU's `World::radiance` draws it, for the straight view (its background,
// what the water mirrors) and for the march (where a curved ray leaves the scene): the
// tabulated sky and the sun and moon disks, every radiance already exposed. The including
// shader binds `sky_map` and `sky_sampler`.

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

// An exposed scene-linear colour as the colour targets hold it: opaque, within half floats.
fn radiance_out(c: vec3<f32>) -> vec4<f32> {
    return vec4<f32>(min(max(c, vec3<f32>(0.0)), vec3<f32>(HALF_MAX)), 1.0);
}

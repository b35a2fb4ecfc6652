// The sky as the CPU's `Sky::radiance` draws it, for the straight view (its background,
// what the water mirrors) and for the march (where a curved ray leaves the scene): the
// tabulated model and the sun and moon disks. The including shader binds `sky_map` and
// `sky_sampler`.

// `SkyBlock` in `blocks.rs`.
struct Sky {
    // toward the sun, and the cosine of the sun disk's radius
    sun_direction: vec3<f32>,
    sun_cos_radius: f32,
    // toward the moon, and the cosine of its radius (above 1: no moon)
    moon_direction: vec3<f32>,
    moon_cos_radius: f32,
    // the sky's vertical optical depth per channel
    sun_tau: vec3<f32>,
    pad: u32,
};

// The sky toward a unit direction: the tabulated model (longitude, latitude), the sun and
// the moon (as the CPU's `Sky::radiance`).
fn sky(s: Sky, d: vec3<f32>) -> vec3<f32> {
    let c = dot(d, s.sun_direction);
    if c > s.sun_cos_radius {
        // Limb darkening, as the CPU's `sun_disk`.
        let t = acos(min(c, 1.0)) / acos(s.sun_cos_radius);
        let mu = sqrt(max(1.0 - t * t, 0.0));
        // Reddened along the Kasten–Young air mass of `d`, as the CPU's `Sky::sun_radiance`.
        let e = max(degrees(asin(clamp(d.y, -1.0, 1.0))), -3.0);
        let m = 1.0 / (sin(radians(e)) + 0.50572 * pow(e + 6.07995, -1.6364));
        return SUN_RADIANCE * (1.0 - LIMB_DARKENING * (1.0 - mu))
            * exp(-EXTINCTION_SCALE * s.sun_tau * m);
    }
    return sky_without_sun(s, d);
}

// The moon, else the tabulated background, toward `d`: what the water mirrors (its sun is
// the glitter).
fn sky_without_sun(s: Sky, d: vec3<f32>) -> vec3<f32> {
    if dot(d, s.moon_direction) > s.moon_cos_radius {
        return MOON_RADIANCE;
    }
    let uv = vec2<f32>(atan2(d.x, d.z) / (2.0 * PI) + 0.5, 0.5 - asin(clamp(d.y, -1.0, 1.0)) / PI);
    return textureSampleLevel(sky_map, sky_sampler, uv, 0.0).xyz;
}


fn srgb(c: vec3<f32>) -> vec4<f32> {
    let x = clamp(c, vec3<f32>(0.0), vec3<f32>(1.0));
    let s = select(1.055 * pow(x, vec3<f32>(1.0 / 2.4)) - 0.055, 12.92 * x, x <= vec3<f32>(0.0031308));
    return vec4<f32>(s, 1.0);
}

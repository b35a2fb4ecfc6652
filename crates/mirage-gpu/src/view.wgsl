// The view transforms of mirage-render's `view`, from exposed scene-linear colour to a
// picture: for the display pass (and the shading probe).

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

// AgX, except past its white, where a highlight shows its hue (`view::agx_keeping_hue`).
fn agx_keeping_hue(c: vec3<f32>) -> vec3<f32> {
    let plain = agx(c);
    let m = max(c.x, max(c.y, c.z));
    let over = clamp(log2(max(m / AGX_WHITE, 1e-12)) / HUE_STOPS, 0.0, 1.0);
    if over <= 0.0 {
        return plain;
    }
    let hue = agx(c * (HUE_LEVEL / m));
    let top = max(max(hue.x, max(hue.y, hue.z)), 1e-6);
    return plain + (hue / top - plain) * over;
}

// An exposed scene-linear colour through the view transform (`view::display`), opaque.
fn display(view: u32, c: vec3<f32>) -> vec4<f32> {
    if view == VIEW_STANDARD {
        return vec4<f32>(srgb_encode(c), 1.0);
    }
    return vec4<f32>(agx_keeping_hue(c), 1.0);
}

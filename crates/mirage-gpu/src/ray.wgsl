// Rays through the field as the march integrates them: the state, the step schedule, the ray
// equation by RK4, and Snell's law through layers. Positions are relative to the camera.

// RK4 substeps per schedule step in what the entry point traces.
var<private> substeps: u32;

// A ray's state: position, v = n·direction, path length, whether it ended on the ground, and
// its layer (layered fields only).
struct Ray {
    x: vec3<f32>,
    v: vec3<f32>,
    s: f32,
    ground: bool,
    layer: u32,
};

fn start(d: vec3<f32>) -> Ray {
    return Ray(vec3<f32>(0.0), d * (1.0 + field(vec3<f32>(0.0)).x), 0.0, false, layer_at(view.camera.position.y));
}

// The step schedule: STEP_FRACTION of the distance travelled (STEP_MIN_M to STEP_MAX_M), so a
// step moves the ray's depth by about the depth test's tolerance.
fn step_length(s: f32) -> f32 {
    return min(clamp(STEP_FRACTION * s + STEP_MIN_M, STEP_MIN_M, STEP_MAX_M), view.camera.s_max_m - s);
}

struct Rate {
    dx: vec3<f32>,
    dv: vec3<f32>,
};

// The ray equation (thesis §4.2): dx/ds = v/n, dv/ds = ∇n.
fn rate(x: vec3<f32>, v: vec3<f32>) -> Rate {
    let f = field(x);
    return Rate(v / (1.0 + f.x), f.yzw);
}

// The change of (x, v) over one classical RK4 step of length h.
fn rk4(x: vec3<f32>, v: vec3<f32>, h: f32) -> Rate {
    let k1 = rate(x, v);
    let k2 = rate(x + k1.dx * (0.5 * h), v + k1.dv * (0.5 * h));
    let k3 = rate(x + k2.dx * (0.5 * h), v + k2.dv * (0.5 * h));
    let k4 = rate(x + k3.dx * h, v + k3.dv * h);
    return Rate((k1.dx + 2.0 * k2.dx + 2.0 * k3.dx + k4.dx) * (h / 6.0), (k1.dv + 2.0 * k2.dv + 2.0 * k3.dv + k4.dv) * (h / 6.0));
}

// One step along the schedule in `substeps` RK4 substeps; a substep that crosses the ground
// ends on it.
fn advance_smooth(r: Ray) -> Ray {
    let h = step_length(r.s) / f32(substeps);
    var out = r;
    for (var i = 0u; i < substeps; i++) {
        let x = out.x;
        let step = rk4(x, out.v, h);
        out.x = x + step.dx;
        out.v += step.dv;
        out.s += h;
        let below = altitude_over(view.field.radius_m, view.camera.position.xyz + out.x);
        if view.field.ground == 1u && below < 0.0 {
            let above = altitude_over(view.field.radius_m, view.camera.position.xyz + x);
            let t = clamp(above / (above - below), 0.0, 1.0);
            out.x = mix(x, out.x, t);
            out.s -= h * (1.0 - t);
            out.ground = true;
            break;
        }
    }
    return out;
}

// One schedule step through constant-index layers, as the core traces them: straight within a
// layer; at an interface the horizontal part of v is kept (Snell) or, where the next layer
// cannot hold it, the vertical part flips (total internal reflection).
fn advance_layered(r: Ray) -> Ray {
    var out = r;
    let h = step_length(r.s);
    var left = h;
    for (var k = 0; k < 64 && left > 0.0; k++) {
        let m = data[out.layer].y;
        let dir = out.v / (1.0 + m);
        let y = view.camera.position.y + out.x.y;
        var t = left;
        var next = -1;
        var ground = false;
        if dir.y > 0.0 && out.layer + 1u < view.field.nodes {
            let tb = (data[out.layer + 1u].x - y) / dir.y;
            if tb < t {
                t = tb;
                next = i32(out.layer) + 1;
            }
        }
        if dir.y < 0.0 {
            if out.layer > 0u {
                let tb = (data[out.layer].x - y) / dir.y;
                if tb < t {
                    t = tb;
                    next = i32(out.layer) - 1;
                }
            }
            if view.field.ground == 1u && -y / dir.y < t {
                t = -y / dir.y;
                next = -1;
                ground = true;
            }
        }
        t = max(t, 0.0);
        out.x += dir * t;
        left -= t;
        if ground {
            out.ground = true;
            break;
        }
        if next < 0 {
            break;
        }
        let m2 = data[u32(next)].y;
        // n2² − |v_horizontal|², kept in differences of n − 1 for f32.
        let q = (m2 - m) * (2.0 + m + m2) + out.v.y * out.v.y;
        if q > 0.0 {
            out.v.y = sign(out.v.y) * sqrt(q);
            out.layer = u32(next);
        } else {
            out.v.y = -out.v.y;
        }
    }
    out.s = r.s + h - left;
    return out;
}

fn advance(r: Ray) -> Ray {
    if view.field.model == MODEL_LAYERED {
        return advance_layered(r);
    }
    return advance_smooth(r);
}

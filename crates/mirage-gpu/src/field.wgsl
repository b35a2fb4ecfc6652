// The core's field models in f32 (`mirage_core::field`): `n − 1` and `∇n` at a point. The
// including shader declares `view` (with `camera: Camera` and `field: Field`) and `data`, the
// profile nodes or layers and then the bumps.

struct Field {
    // a MODEL_* code, ground (0/1), profile nodes or layers at the start of `data`, bumps after
    model: u32,
    ground: u32,
    nodes: u32,
    bumps: u32,
    // the model's parameters in the core's order
    p0: vec4<f32>,
    p1: vec4<f32>,
    // the sphere's radius (m), 0 for the flat Earth
    radius_m: f32,
};

// Bumps the next `field` evaluates: `view.field.bumps`, or 0 for the altitude model alone.
var<private> bump_count: u32;

fn sigmoid(z: f32) -> f32 {
    if z >= 0.0 {
        return 1.0 / (1.0 + exp(-z));
    }
    let e = exp(z);
    return e / (1.0 + e);
}

// f_logistic(L, k, x0, x) and its derivative in x (thesis Eq. 4.3).
// 1 − s is taken as sigmoid(−z): in f32 the difference would lose the slope where s ≈ 1.
fn logistic(l: f32, k: f32, x0: f32, x: f32) -> vec2<f32> {
    let z = (x - x0) / k;
    let s = sigmoid(z);
    return vec2<f32>(l * s, l * s * sigmoid(-z) / k);
}

// The PCHIP profile through the nodes, extended linearly beyond them, as the core does.
fn profile(h: f32) -> vec2<f32> {
    let first = data[0];
    let last = data[view.field.nodes - 1u];
    if h <= first.x {
        return vec2<f32>(first.y + first.z * (h - first.x), first.z);
    }
    if h >= last.x {
        return vec2<f32>(last.y + last.z * (h - last.x), last.z);
    }
    var lo = 0u;
    var hi = view.field.nodes - 1u;
    while hi - lo > 1u {
        let mid = (lo + hi) / 2u;
        if data[mid].x <= h {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let a = data[lo];
    let b = data[hi];
    let dh = b.x - a.x;
    let t = (h - a.x) / dh;
    let t2 = t * t;
    let t3 = t2 * t;
    // Hermite form about the lower node with the step to the next (a.w, from f64): nearby
    // values of n − 1 would cancel in f32.
    let n = a.y + (3.0 * t2 - 2.0 * t3) * a.w + (t3 - 2.0 * t2 + t) * a.z * dh + (t3 - t2) * b.z * dh;
    let dn = (6.0 * t - 6.0 * t2) * a.w / dh + (3.0 * t2 - 4.0 * t + 1.0) * a.z + (3.0 * t2 - 2.0 * t) * b.z;
    return vec2<f32>(n, dn);
}

// Which layer holds height h: the number of interfaces (bases above the lowest) at or below it.
fn layer_at(h: f32) -> u32 {
    var k = 0u;
    for (var i = 1u; i < view.field.nodes; i++) {
        if data[i].x <= h {
            k = i;
        }
    }
    return k;
}

// n(h) − 1 and dn/dh of the altitude model.
fn altitude(h: f32) -> vec2<f32> {
    let p0 = view.field.p0;
    let p1 = view.field.p1;
    switch view.field.model {
        case MODEL_LOGISTIC: {
            // The logistic approximation (thesis Eq. 4.3), normalized and scaled.
            let norm = abs(p0.x) + abs(p0.y) + abs(p0.z);
            if norm == 0.0 {
                return vec2<f32>(0.0, 0.0);
            }
            let bg = logistic(p0.x, p1.x, 0.0, h);
            let inv = logistic(p0.y, -p1.y, p0.w, h);
            let hs = logistic(p0.z, p1.z, 0.0, h);
            return (bg + inv + hs) * (p1.w / norm);
        }
        case MODEL_GRADIENT: {
            // n² = n0² + α·h with n0 − 1 as p0.x, kept in differences from 1 for f32.
            let q = p0.x * (2.0 + p0.x) + p0.y * h;
            let m = q / (sqrt(1.0 + q) + 1.0);
            return vec2<f32>(m, p0.y / (2.0 * (1.0 + m)));
        }
        case MODEL_PROFILE: {
            return profile(h);
        }
        case MODEL_LAYERED: {
            return vec2<f32>(data[layer_at(h)].y, 0.0);
        }
        default: {
            // APM (thesis Eq. 4.2): T0, r_T, ΔT_inv, h_ciso, a, ΔT_hotspot, h_hotspot, d0; n − 1
            // by Gladstone–Dale from P/T.
            let z = (p0.w - h) / p1.x;
            let s = sigmoid(z);
            let hot = p1.y * exp(-(h - p1.z) / p1.w);
            let t = p0.x + p0.y * h - p0.z * sigmoid(-z) + hot;
            let dt = p0.y - p0.z * s * sigmoid(-z) / p1.x - hot / p1.w;
            var pr = P_REF;
            var dpr = 0.0;
            if view.field.model == MODEL_APM_HYDROSTATIC {
                let tb = p0.x + p0.y * h;
                if abs(p0.y) > 1e-12 {
                    pr = P_REF * pow(tb / p0.x, -G_M_OVER_R / p0.y);
                } else {
                    pr = P_REF * exp(-h * G_M_OVER_R / p0.x);
                }
                dpr = -pr * G_M_OVER_R / tb;
            }
            return vec2<f32>(GLADSTONE_DALE * pr / t, GLADSTONE_DALE * (dpr / t - pr * dt / (t * t)));
        }
    }
}

// n − 1 and ∇n at a camera-relative point: the altitude model plus the Gaussian bumps.
fn field(x: vec3<f32>) -> vec4<f32> {
    let p = view.camera.position.xyz + x;
    let m = altitude(altitude_over(view.field.radius_m, p));
    var out = vec4<f32>(m.x, up_over(view.field.radius_m, p) * m.y);
    for (var b = 0u; b < bump_count; b++) {
        let c = data[view.field.nodes + 2u * b];
        let r2 = c.w * c.w;
        let d = p - c.xyz;
        let q = dot(d, d) / r2;
        if q <= BUMP_CUTOFF_Q {
            let dn = data[view.field.nodes + 2u * b + 1u].x * exp(-0.5 * q);
            out += vec4<f32>(dn, d * (-dn / r2));
        }
    }
    return out;
}

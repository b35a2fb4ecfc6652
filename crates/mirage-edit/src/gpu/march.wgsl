// Curved rays on the GPU by the thesis's method (ch. 5): each pixel's ray is integrated with
// RK4 through the altitude model (parameters as uniforms) and stops where it passes behind
// the straight view's depth buffer; it then shows the straight view's colour there. Rays
// that reach the ground take the ground's colour where the straight view sees it; rays that
// leave show the straight view toward their final direction. Positions are relative to the
// camera, heights absolute.

struct View {
    position: vec4<f32>,
    forward: vec4<f32>,
    right: vec4<f32>,
    up: vec4<f32>,
    // width, height, focal length (px), longest path (m)
    size: vec4<f32>,
    // model (0 logistic, 1 APM hydrostatic, 2 APM constant pressure, 3 gradient), ground, 0, 0
    model: vec4<u32>,
    p0: vec4<f32>,
    p1: vec4<f32>,
};

@group(0) @binding(0) var<uniform> view: View;
@group(0) @binding(1) var straight_color: texture_2d<f32>;
@group(0) @binding(2) var straight_depth: texture_2d<f32>;
@group(0) @binding(3) var out_color: texture_storage_2d<rgba8unorm, write>;

const SKY_DEPTH: f32 = 1.0e9;
const G_M_OVER_R: f32 = 0.034163195;
const GLADSTONE_DALE: f32 = 8.33254e-7; // (n − 1)·T/P at 288.15 K, 101 325 Pa
const P_REF: f32 = 101325.0;

fn sigmoid(z: f32) -> f32 {
    if z >= 0.0 {
        return 1.0 / (1.0 + exp(-z));
    }
    let e = exp(z);
    return e / (1.0 + e);
}

// f_logistic(L, k, x0, x) and its derivative in x (thesis Eq. 4.3).
fn logistic(l: f32, k: f32, x0: f32, x: f32) -> vec2<f32> {
    let s = sigmoid((x - x0) / k);
    return vec2<f32>(l * s, l * s * (1.0 - s) / k);
}

// n(h) − 1 and dn/dh.
fn index(h: f32) -> vec2<f32> {
    let p0 = view.p0;
    let p1 = view.p1;
    switch view.model.x {
        case 0u: {
            let norm = abs(p0.x) + abs(p0.y) + abs(p0.z);
            if norm == 0.0 {
                return vec2<f32>(0.0, 0.0);
            }
            let bg = logistic(p0.x, p1.x, 0.0, h);
            let inv = logistic(p0.y, -p1.y, p0.w, h);
            let hs = logistic(p0.z, p1.z, 0.0, h);
            return (bg + inv + hs) * (p1.w / norm);
        }
        case 3u: {
            let n = sqrt(p0.x * p0.x + p0.y * h);
            return vec2<f32>(n - 1.0, p0.y / (2.0 * n));
        }
        default: {
            // APM: T0, r_T, ΔT_inv, h_ciso, a, ΔT_hotspot, h_hotspot, d0.
            let s = sigmoid((p0.w - h) / p1.x);
            let hot = p1.y * exp(-(h - p1.z) / p1.w);
            let t = p0.x + p0.y * h + p0.z * s - p0.z + hot;
            let dt = p0.y - p0.z * s * (1.0 - s) / p1.x - hot / p1.w;
            var pr = P_REF;
            var dpr = 0.0;
            if view.model.x == 1u {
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

struct Rate {
    dx: vec3<f32>,
    dv: vec3<f32>,
};

fn rate(x: vec3<f32>, v: vec3<f32>) -> Rate {
    let m = index(view.position.y + x.y);
    return Rate(v / (1.0 + m.x), vec3<f32>(0.0, m.y, 0.0));
}

// Pixel coordinates of a camera-relative point (x, y) and its depth (z), z ≤ 0 behind.
fn project(q: vec3<f32>) -> vec3<f32> {
    let z = dot(q, view.forward.xyz);
    let k = view.size.z / max(z, 1e-6);
    return vec3<f32>(0.5 * view.size.x + k * dot(q, view.right.xyz), 0.5 * view.size.y - k * dot(q, view.up.xyz), z);
}

fn inside(p: vec3<f32>) -> bool {
    return p.z > 0.0 && p.x >= 0.0 && p.y >= 0.0 && p.x < view.size.x && p.y < view.size.y;
}

fn color_at(p: vec2<f32>) -> vec4<f32> {
    let c = clamp(vec2<i32>(p), vec2<i32>(0, 0), vec2<i32>(i32(view.size.x) - 1, i32(view.size.y) - 1));
    return textureLoad(straight_color, c, 0);
}

fn depth_at(p: vec2<f32>) -> f32 {
    return textureLoad(straight_depth, vec2<i32>(p), 0).x;
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if f32(id.x) >= view.size.x || f32(id.y) >= view.size.y {
        return;
    }
    let f = view.size.z;
    let d = normalize(view.forward.xyz + view.right.xyz * ((f32(id.x) + 0.5 - 0.5 * view.size.x) / f) - view.up.xyz * ((f32(id.y) + 0.5 - 0.5 * view.size.y) / f));
    var x = vec3<f32>(0.0, 0.0, 0.0);
    var v = d * (1.0 + index(view.position.y).x);
    var s = 0.0;
    var color = vec4<f32>(-1.0);
    for (var i = 0; i < 1024; i++) {
        if s >= view.size.w {
            break;
        }
        let h = min(clamp(0.05 * s + 1.0, 1.0, 500.0), view.size.w - s);
        let k1 = rate(x, v);
        let k2 = rate(x + k1.dx * (0.5 * h), v + k1.dv * (0.5 * h));
        let k3 = rate(x + k2.dx * (0.5 * h), v + k2.dv * (0.5 * h));
        let k4 = rate(x + k3.dx * h, v + k3.dv * h);
        let nx = x + (k1.dx + 2.0 * k2.dx + 2.0 * k3.dx + k4.dx) * (h / 6.0);
        let nv = v + (k1.dv + 2.0 * k2.dv + 2.0 * k3.dv + k4.dv) * (h / 6.0);
        // Walk the chord in steps of about a pixel, looking for the straight surface behind it.
        let pa = project(x);
        let pb = project(nx);
        let pieces = clamp(u32(ceil(distance(pa.xy, pb.xy))), 1u, 64u);
        for (var j = 1u; j <= pieces; j++) {
            let q = mix(x, nx, f32(j) / f32(pieces));
            if view.model.y == 1u && view.position.y + q.y < 0.0 {
                // The ground: where the chord crosses y = 0.
                let t = (view.position.y + x.y) / (x.y - q.y);
                let g = project(mix(x, q, clamp(t, 0.0, 1.0)));
                color = color_at(g.xy);
                break;
            }
            let p = project(q);
            if inside(p) {
                let db = depth_at(p.xy);
                if db < SKY_DEPTH && p.z >= db * 0.9999 && p.z <= db * 1.05 + 1.0 {
                    color = color_at(p.xy);
                    break;
                }
            }
        }
        if color.x >= 0.0 {
            break;
        }
        x = nx;
        v = nv;
        s += h;
    }
    if color.x < 0.0 {
        // Left the scene: the straight view toward the final direction.
        let far = project(normalize(v) * 1.0e6);
        color = color_at(far.xy);
    }
    textureStore(out_color, vec2<i32>(id.xy), vec4<f32>(color.xyz, 1.0));
}

// Twin of src/fastmath.rs: tanh, atan2 and small-angle sin/cos from
// +, -, *, / only, so CPU and GPU evaluate the same expressions. PI_F,
// FRAC_PI_2_F and FRAC_PI_4_F are generated from fastmath's constants.

fn tanh_approx(x_in: f32) -> f32 {
    let x = clamp(x_in, -7.905311, 7.905311);
    let x2 = x * x;
    var p = x2 * -2.7607685e-16 + 2.0001879e-13;
    p = x2 * p + -8.6046715e-11;
    p = x2 * p + 5.122297e-8;
    p = x2 * p + 1.4857224e-5;
    p = x2 * p + 6.3726193e-4;
    p = x2 * p + 4.8935246e-3;
    p = p * x;
    var q = x2 * 1.1982584e-6 + 1.185347e-4;
    q = x2 * q + 2.2684346e-3;
    q = x2 * q + 4.893525e-3;
    return p / q;
}

fn atan_01(t: f32) -> f32 {
    let mid = t > 0.41421357;
    let xr = select(t, (t - 1.0) / (t + 1.0), mid);
    let y0 = select(0.0, FRAC_PI_4_F, mid);
    let z = xr * xr;
    let p = (((8.0537445e-2 * z - 1.3877686e-1) * z + 1.9977711e-1) * z - 3.333295e-1) * z * xr + xr;
    return y0 + p;
}

fn atan2_approx(y: f32, x: f32) -> f32 {
    let ax = abs(x);
    let ay = abs(y);
    let mx = max(ax, ay);
    let mn = min(ax, ay);
    let t = mn / max(mx, 1e-30);
    var a = atan_01(t);
    if (ay > ax) {
        a = FRAC_PI_2_F - a;
    }
    if (x < 0.0) {
        a = PI_F - a;
    }
    if (y < 0.0) {
        a = -a;
    }
    return a;
}

// (cos a, sin a) for |a| <= 0.5.
fn sincos_small(a: f32) -> vec2<f32> {
    let a2 = a * a;
    let s = a * (1.0 + a2 * (-1.0 / 6.0 + a2 * (1.0 / 120.0 + a2 * (-1.0 / 5040.0))));
    let c = 1.0 + a2 * (-0.5 + a2 * (1.0 / 24.0 + a2 * (-1.0 / 720.0 + a2 * (1.0 / 40320.0))));
    return vec2<f32>(c, s);
}

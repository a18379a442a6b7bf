// Bilinear wind sampling, clamped at the grid's edge: the one sampler every
// kernel uses (WGSL cannot pass a storage array to a function, so a kernel
// finds the cell with wind_cell, reads its four nodes, and mixes them with
// wind_mix). Twin of plume::wind_sample.

struct WindCell {
    // index of the cell's lower-left node within one grid
    n: u32,
    fx: f32,
    fy: f32,
}

fn wind_cell(x: f32, y: f32, x0: f32, y0: f32, dx: f32, wnx: u32, wny: u32) -> WindCell {
    let gx = clamp((x - x0) / dx, 0.0, f32(wnx - 1u));
    let gy = clamp((y - y0) / dx, 0.0, f32(wny - 1u));
    let i0 = min(u32(floor(gx)), wnx - 2u);
    let j0 = min(u32(floor(gy)), wny - 2u);
    return WindCell(j0 * wnx + i0, gx - f32(i0), gy - f32(j0));
}

fn wind_mix(c: WindCell, w00: vec2<f32>, w10: vec2<f32>, w01: vec2<f32>, w11: vec2<f32>) -> vec2<f32> {
    let a = w00 * (1.0 - c.fx) + w10 * c.fx;
    let b = w01 * (1.0 - c.fx) + w11 * c.fx;
    return a * (1.0 - c.fy) + b * c.fy;
}

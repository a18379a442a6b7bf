// plume_raster: concentration of 4 consecutive cells (one packed u32 word),
// one invocation per word. Sums live filaments in slot order, rounds to u8.
// Twin: plume::cpu::plume_raster.

// Adds filament f's contribution to the 4 cells at x = cx, y = cy.
fn add_filament(c0: vec4<f32>, f: Filament, cx: vec4<f32>, cy: f32) -> vec4<f32> {
    var c = c0;
    let dy = cy - f.y;
    let dy2 = dy * dy;
    if (dy2 > f.rc2) {
        return c;
    }
    for (var j = 0u; j < 4u; j = j + 1u) {
        let dx = cx[j] - f.x;
        let d2 = dx * dx + dy2;
        if (d2 <= f.rc2) {
            c[j] = c[j] + f.amp * exp(d2 * f.neg_inv_r2);
        }
    }
    return c;
}

// Rounds 4 cells to u8 and packs them into one word (cell j in byte j).
fn pack_cells(c: vec4<f32>) -> u32 {
    var packed = 0u;
    for (var j = 0u; j < 4u; j = j + 1u) {
        let q = u32(min(floor(c[j] + 0.5), 255.0));
        packed = packed | (q << (8u * j));
    }
    return packed;
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn plume_raster(@builtin(global_invocation_id) gid: vec3<u32>) {
    let w = gid.x;
    let wpr = ps.nx / 4u;
    let words = wpr * ps.ny;
    if (w >= words || st.record == 0u) {
        return;
    }
    let row = w / wpr;
    let col = (w % wpr) * 4u;
    let cy = (f32(row) + 0.5) * ps.cell;
    var c = vec4<f32>(0.0, 0.0, 0.0, 0.0);
    let cx = (vec4<f32>(f32(col), f32(col + 1u), f32(col + 2u), f32(col + 3u)) + 0.5) * ps.cell;
    for (var k = 0u; k < ps.n_slots; k = k + 1u) {
        let f = filaments[k];
        if (f.rc2 <= 0.0) {
            continue;
        }
        c = add_filament(c, f, cx, cy);
    }
    conc_frames[st.frame * words + w] = pack_cells(c);
}

// plume_raster_tiled: the same words, one workgroup per tile of TILE_W words
// x (WORKGROUP_SIZE / TILE_W) rows. The workgroup first culls the filament
// slots against the tile (a conservative test with a margin: a filament is
// dropped only when no cell centre of the tile can lie within its cutoff),
// compacting the survivors in slot order with a prefix sum; each invocation
// then runs plume_raster's loop over the survivors only. Same terms, same
// order, same expressions: the same bits as plume_raster (tested). Behind a
// switch (plume::gpu::Raster::TileCull).

const TILE_W: u32 = 4u;

var<workgroup> scan: array<u32, WORKGROUP_SIZE>;
var<workgroup> survivors: array<u32, WORKGROUP_SIZE>;

@compute @workgroup_size(WORKGROUP_SIZE)
fn plume_raster_tiled(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(local_invocation_index) li: u32,
) {
    let wpr = ps.nx / 4u;
    let tile_h = WORKGROUP_SIZE / TILE_W;
    let tiles_x = (wpr + TILE_W - 1u) / TILE_W;
    let tx = wg.x % tiles_x;
    let ty = wg.x / tiles_x;
    let wc = tx * TILE_W + li % TILE_W;
    let row = ty * tile_h + li / TILE_W;
    let valid = wc < wpr && row < ps.ny && st.record != 0u;
    // the tile's extreme cell centres, by the per-cell expressions below
    let col_lo = tx * TILE_W * 4u;
    let col_hi = min((tx + 1u) * TILE_W, wpr) * 4u - 1u;
    let row_lo = ty * tile_h;
    let row_hi = min((ty + 1u) * tile_h, ps.ny) - 1u;
    let x_lo = (f32(col_lo) + 0.5) * ps.cell;
    let x_hi = (f32(col_hi) + 0.5) * ps.cell;
    let y_lo = (f32(row_lo) + 0.5) * ps.cell;
    let y_hi = (f32(row_hi) + 0.5) * ps.cell;
    let col = wc * 4u;
    let cy = (f32(row) + 0.5) * ps.cell;
    var c = vec4<f32>(0.0, 0.0, 0.0, 0.0);
    let cx = (vec4<f32>(f32(col), f32(col + 1u), f32(col + 2u), f32(col + 3u)) + 0.5) * ps.cell;
    for (var base = 0u; base < ps.n_slots; base = base + WORKGROUP_SIZE) {
        let k = base + li;
        var keep = 0u;
        if (k < ps.n_slots) {
            let f = filaments[k];
            if (f.rc2 > 0.0) {
                let ddx = max(max(x_lo - f.x, f.x - x_hi), 0.0);
                let ddy = max(max(y_lo - f.y, f.y - y_hi), 0.0);
                if (ddx * ddx + ddy * ddy <= f.rc2 * 1.001 + 1e-6) {
                    keep = 1u;
                }
            }
        }
        scan[li] = keep;
        workgroupBarrier();
        // inclusive prefix sum (Hillis-Steele)
        for (var off = 1u; off < WORKGROUP_SIZE; off = off * 2u) {
            var v = 0u;
            if (li >= off) {
                v = scan[li - off];
            }
            workgroupBarrier();
            scan[li] = scan[li] + v;
            workgroupBarrier();
        }
        if (keep == 1u) {
            survivors[scan[li] - 1u] = k;
        }
        let n = scan[WORKGROUP_SIZE - 1u];
        workgroupBarrier();
        if (valid) {
            for (var i = 0u; i < n; i = i + 1u) {
                c = add_filament(c, filaments[survivors[i]], cx, cy);
            }
        }
        workgroupBarrier();
    }
    if (!valid) {
        return;
    }
    conc_frames[st.frame * (wpr * ps.ny) + row * wpr + wc] = pack_cells(c);
}

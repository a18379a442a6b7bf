//! Every WGSL kernel parses and validates with naga, and the WGSL structs
//! have exactly the Rust structs' layout (sizes and member offsets).

use std::mem::{offset_of, size_of};

use gpuevo::gpu::shaders;
use gpuevo::plume::{Filament, PlumeStatic, PlumeStep};

fn parse(src: &str, entry: &str) -> naga::Module {
    let module = naga::front::wgsl::parse_str(src)
        .unwrap_or_else(|e| panic!("{entry}: {}", e.emit_to_string(src)));
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::default(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("{entry} fails validation: {e:?}"));
    assert!(
        module.entry_points.iter().any(|e| e.name == entry),
        "{entry}: entry point missing"
    );
    module
}

#[test]
fn every_kernel_validates_with_naga() {
    let all = shaders::all();
    assert!(all.len() >= 4);
    for k in all {
        parse(&k.source, k.entry);
    }
}

macro_rules! rust_layout {
    ($t:ty; $($f:ident),* $(,)?) => {
        (size_of::<$t>(), vec![$((stringify!($f), offset_of!($t, $f))),*])
    };
}

fn wgsl_layout(module: &naga::Module, name: &str) -> (usize, Vec<(String, usize)>) {
    for (_, ty) in module.types.iter() {
        if ty.name.as_deref() == Some(name) {
            if let naga::TypeInner::Struct { members, span } = &ty.inner {
                return (
                    *span as usize,
                    members
                        .iter()
                        .map(|m| (m.name.clone().unwrap(), m.offset as usize))
                        .collect(),
                );
            }
        }
    }
    panic!("struct {name} not found in WGSL");
}

fn check(module: &naga::Module, name: &str, rust: (usize, Vec<(&str, usize)>)) {
    let (wsize, wmembers) = wgsl_layout(module, name);
    assert_eq!(
        wsize, rust.0,
        "{name}: WGSL size {wsize} vs Rust {}",
        rust.0
    );
    let r: Vec<(String, usize)> = rust
        .1
        .into_iter()
        .map(|(n, o)| (n.to_string(), o))
        .collect();
    assert_eq!(
        wmembers, r,
        "{name}: member names/offsets differ between WGSL and Rust"
    );
}

#[test]
fn plume_struct_layouts_match_rust() {
    let k = &shaders::plume_kernels()[0];
    let m = parse(&k.source, k.entry);
    check(
        &m,
        "PlumeStatic",
        rust_layout!(PlumeStatic; key, nx, ny, wnx, wny, n_slots, fil_per_puff, ou_len, cell, dt, wx0, wy0,
            wdx, wind_mean, gust_sigma, meander_sigma, shear_sigma, lag_per_node, src_x, src_y, r0_sq,
            growth_dt, walk_sigma, init_spread, peak0, cutoff, kill_x, kill_y_lo, kill_y_hi, area, eddy_a, eddy_b),
    );
    check(
        &m,
        "PlumeStep",
        rust_layout!(PlumeStep; step, record, frame, release, release_slot, _pad0, _pad1, _pad2),
    );
    check(
        &m,
        "Filament",
        rust_layout!(Filament; x, y, r2, amp, rc2, neg_inv_r2, _pad0, _pad1),
    );
}

#[test]
fn rng_purpose_constants_match() {
    let src = shaders::RNG;
    for (name, v) in [
        ("P_EDDY_X", gpuevo::rng::purpose::EDDY_X),
        ("P_EDDY_Y", gpuevo::rng::purpose::EDDY_Y),
        ("P_FIL_INIT_X", gpuevo::rng::purpose::FIL_INIT_X),
        ("P_FIL_INIT_Y", gpuevo::rng::purpose::FIL_INIT_Y),
        ("P_FIL_WALK_X", gpuevo::rng::purpose::FIL_WALK_X),
        ("P_FIL_WALK_Y", gpuevo::rng::purpose::FIL_WALK_Y),
    ] {
        let line = format!("const {name}: u32 = {v}u;");
        assert!(src.contains(&line), "rng.wgsl lacks `{line}`");
    }
}

#[test]
fn robot_struct_layouts_match_rust() {
    use gpuevo::eval::gpu::RobotChunk;
    use gpuevo::robot::{RobotState, RobotStatic};
    let src = gpuevo::eval::gpu::kernel_source();
    let m = parse(&src, "robots_step");
    check(
        &m,
        "RobotStatic",
        rust_layout!(RobotStatic; n_robots, steps, _pad1, thr, nx, ny, wnx, wny, cell, area, border, dt, wx0, wy0, wdx,
            v_max, psi_dot_max, cf_alpha, c_max, near_r2, src_x, src_y, cf_floor, _pad0),
    );
    check(
        &m,
        "RobotChunk",
        rust_layout!(RobotChunk; k0, k1, robot0, count, src_x, src_y, _pad0, _pad1),
    );
    check(
        &m,
        "RobotState",
        rust_layout!(RobotState; x, y, hx, hy, cf, c_sum, genome, passed, n, h, entity, key),
    );
    for (name, v) in [
        ("P_TOROID_X", gpuevo::rng::purpose::TOROID_X),
        ("P_TOROID_Y", gpuevo::rng::purpose::TOROID_Y),
    ] {
        assert!(shaders::RNG.contains(&format!("const {name}: u32 = {v}u;")));
    }
}

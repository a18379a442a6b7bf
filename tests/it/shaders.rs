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
fn generated_constants_carry_the_rust_values() {
    let c = shaders::constants();
    for (name, v) in gpuevo::rng::purpose::ALL {
        let line = format!("const P_{name}: u32 = {v}u;");
        assert!(c.contains(&line), "constants() lacks `{line}`");
    }
    for (name, v) in [
        ("N_IN", gpuevo::ctrnn::N_IN),
        ("N_HID", gpuevo::ctrnn::N_HID),
        ("N_OUT", gpuevo::ctrnn::N_OUT),
        ("N_GENES", gpuevo::ctrnn::N_GENES),
        ("G_INV_TAU", gpuevo::ctrnn::INV_TAU),
        ("WORKGROUP_SIZE", shaders::WORKGROUP_SIZE as usize),
        ("CHUNK_STEPS", gpuevo::robot::CHUNK_STEPS as usize),
        ("GENOME_SLOTS", shaders::GENOME_SLOTS as usize),
        (
            "WEIGHT_SLOTS",
            shaders::GENOME_SLOTS as usize * gpuevo::ctrnn::N_GENES,
        ),
        ("PAGE_SCENARIOS", shaders::PAGE_SCENARIOS),
        ("ROW_BITS", shaders::ROW_BITS as usize),
        ("ROW_MASK", shaders::ROW_MASK as usize),
        ("NO_ROBOT", shaders::NO_ROBOT as usize),
    ] {
        assert!(c.contains(&format!("const {name}: u32 = {v}u;")), "{name}");
    }
    // every kernel is assembled on top of the generated constants
    for k in shaders::all() {
        assert!(k.source.starts_with(&c), "{} lacks the constants", k.entry);
    }
    // and the values survive naga's parse: the workgroup size it reflects
    let k = shaders::robots_step(shaders::Weights::Workgroup);
    let m = parse(&k.source, k.entry);
    let ep = m.entry_points.iter().find(|e| e.name == k.entry).unwrap();
    assert_eq!(ep.workgroup_size, [shaders::WORKGROUP_SIZE, 1, 1]);
}

/// No size or tag shared with Rust is written as a literal in a `.wgsl`
/// file: array lengths, workgroup sizes and RNG purposes come from
/// `shaders::constants()` only, and nothing it generates is declared again.
#[test]
fn no_shared_literal_in_wgsl_files() {
    let generated: Vec<String> = shaders::constants()
        .lines()
        .filter_map(|l| l.strip_prefix("const "))
        .map(|l| l.split(':').next().unwrap().trim().to_string())
        .collect();
    assert!(generated.len() > 20);
    let mut problems = Vec::new();
    for (file, text) in shaders::FILES {
        // the files as they are on disk (the registry compiles them in)
        let path = format!("{}/shaders/{file}", env!("CARGO_MANIFEST_DIR"));
        assert_eq!(std::fs::read_to_string(&path).unwrap(), text, "{path}");
        for (i, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap();
            let at = format!("shaders/{file}:{}: {}", i + 1, line.trim());
            if let Some(p) = code.find("@workgroup_size(") {
                if code[p + 16..]
                    .trim_start()
                    .starts_with(|c: char| c.is_ascii_digit())
                {
                    problems.push(format!("{at}: literal workgroup size"));
                }
            }
            let mut rest = code;
            while let Some(p) = rest.find("array<") {
                let inner = &rest[p + 6..];
                let end = inner.find('>').unwrap_or(inner.len());
                if let Some((_, n)) = inner[..end].split_once(',') {
                    if n.trim().starts_with(|c: char| c.is_ascii_digit()) {
                        problems.push(format!("{at}: literal array length"));
                    }
                }
                rest = &inner[end.min(inner.len())..];
            }
            if let Some(decl) = code.trim_start().strip_prefix("const ") {
                let name = decl.split(':').next().unwrap().trim();
                if generated.iter().any(|g| g == name) || name.starts_with("P_") {
                    problems.push(format!("{at}: redeclares a generated constant"));
                }
            }
        }
    }
    // the WGSL files themselves are all registered
    let on_disk = walk(&format!("{}/shaders", env!("CARGO_MANIFEST_DIR")));
    assert_eq!(
        on_disk.len(),
        shaders::FILES.len(),
        "unregistered .wgsl files: {on_disk:?}"
    );
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

fn walk(dir: &str) -> Vec<String> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(walk(p.to_str().unwrap()));
        } else if p.extension().is_some_and(|x| x == "wgsl") {
            out.push(p.display().to_string());
        }
    }
    out
}

#[test]
fn robot_struct_layouts_match_rust() {
    use gpuevo::robot::{RobotDispatch, RobotState, RobotStatic, ScenarioSlot};
    for weights in [shaders::Weights::Private, shaders::Weights::Workgroup] {
        let k = shaders::robots_step(weights);
        let m = parse(&k.source, k.entry);
        check(
            &m,
            "RobotStatic",
            rust_layout!(RobotStatic; thr, nx, ny, wnx, wny, cell, area, border, dt, wx0, wy0, wdx,
                v_max, psi_dot_max, cf_alpha, c_max, near_r2, cf_floor, _pad0, _pad1),
        );
        check(
            &m,
            "ScenarioSlot",
            rust_layout!(ScenarioSlot; src_x, src_y, conc_base, wind_base),
        );
        check(
            &m,
            "RobotDispatch",
            rust_layout!(RobotDispatch; k0, k1, wg0, wg_end, meta0, _pad0, _pad1, _pad2, slots),
        );
        check(
            &m,
            "RobotState",
            rust_layout!(RobotState; x, y, hx, hy, cf, c_sum, genome, passed, n, h, entity, key),
        );
    }
}

/// Every loop of every kernel is bounded, the one obligation of creating
/// the modules without naga's forced loop bounding
/// (`gpu::GpuContext::pipeline`): no `loop` or `while`, and every `for` is
/// `for (var v = init; v < bound; v = v + step)` with a positive constant
/// step (or `v = v * 2u` from a non-zero literal), a bound that is a
/// constant, a uniform's field or an immutable `let`, and a body that never
/// assigns `v`. With u32 arithmetic such a loop ends: a step of 1 never
/// wraps before `v < bound` fails, and the other bounds (workgroup sizes,
/// filament slots, genome-row sizes) are counts of buffer elements, far
/// below 2^32 minus the step.
#[test]
fn every_kernel_loop_is_bounded() {
    let generated: Vec<String> = shaders::constants()
        .lines()
        .filter_map(|l| l.strip_prefix("const "))
        .map(|l| l.split(':').next().unwrap().trim().to_string())
        .collect();
    let mut loops = 0;
    for k in shaders::all() {
        // the code without comments
        let src: String = k
            .source
            .lines()
            .map(|l| l.split("//").next().unwrap())
            .collect::<Vec<_>>()
            .join("\n");
        let words: Vec<&str> = src
            .split(|c: char| !(c.is_alphanumeric() || c == '_'))
            .collect();
        assert!(
            !words.contains(&"loop") && !words.contains(&"while"),
            "{}: a loop or while loop",
            k.entry
        );
        let lets: Vec<&str> = src
            .lines()
            .filter_map(|l| l.trim_start().strip_prefix("let "))
            .map(|l| l.split([' ', ':', '=']).next().unwrap())
            .collect();
        let mut rest = src.as_str();
        while let Some(p) = rest.find("for (") {
            loops += 1;
            let after = &rest[p + 5..];
            let close = after.find(')').unwrap();
            let header = &after[..close];
            let parts: Vec<&str> = header.split(';').map(str::trim).collect();
            assert_eq!(parts.len(), 3, "{}: for ({header})", k.entry);
            let v = parts[0]
                .strip_prefix("var ")
                .and_then(|s| s.split('=').next())
                .map(str::trim)
                .unwrap_or_else(|| panic!("{}: for ({header}) declares no var", k.entry));
            let init = parts[0].split('=').nth(1).unwrap().trim();
            let bound = parts[1]
                .strip_prefix(&format!("{v} < "))
                .unwrap_or_else(|| panic!("{}: for ({header}): not `{v} < bound`", k.entry));
            let is_const = |s: &str| {
                s.trim_end_matches('u').parse::<u64>().is_ok() || generated.iter().any(|g| g == s)
            };
            let uniform_field = ["rs.", "dp.", "ps.", "st.", "fs."].iter().any(|u| {
                bound.starts_with(u) && bound[3..].chars().all(|c| c.is_alphanumeric() || c == '_')
            });
            assert!(
                is_const(bound) || uniform_field || lets.contains(&bound),
                "{}: for ({header}): bound {bound} is not a constant, uniform field or let",
                k.entry
            );
            let step = parts[2]
                .strip_prefix(&format!("{v} = {v} "))
                .unwrap_or_else(|| panic!("{}: for ({header}): not `{v} = {v} op step`", k.entry));
            let ok = match step.split_once(' ') {
                Some(("+", s)) => is_const(s) && s.trim_end_matches('u') != "0",
                Some(("*", "2u")) => init
                    .trim_end_matches('u')
                    .parse::<u64>()
                    .is_ok_and(|i| i > 0),
                _ => false,
            };
            assert!(ok, "{}: for ({header}): step {step}", k.entry);
            // the body, to its matching brace, never assigns v
            let body_start = after[close..].find('{').unwrap() + close + 1;
            let mut depth = 1;
            let mut end = body_start;
            for (i, c) in after[body_start..].char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' => depth -= 1,
                    _ => {}
                }
                if depth == 0 {
                    end = body_start + i;
                    break;
                }
            }
            let body = &after[body_start..end];
            for op in ["=", "+=", "-=", "*=", "++", "--"] {
                for (i, _) in body.match_indices(&format!("{v} {op}")) {
                    let before = body[..i].chars().last();
                    let next = body[i + v.len() + 1 + op.len()..].chars().next();
                    // `v` itself (not the tail of a longer name or a field)
                    let is_v = !before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == '.');
                    let compares = op == "=" && next == Some('=');
                    let assigns = is_v && !compares;
                    assert!(
                        !assigns,
                        "{}: the body of for ({header}) assigns {v}",
                        k.entry
                    );
                }
            }
            rest = &after[close..];
        }
    }
    assert!(
        loops >= 8,
        "only {loops} loops found: the scan would prove little"
    );
}

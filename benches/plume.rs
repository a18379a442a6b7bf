//! Plume generation throughput (criterion). Each iteration generates a
//! shortened scenario, spin-up included, and waits for the device. The CPU
//! twin runs on all cores; the GPU rows use the adapter wgpu finds (the
//! software adapter on a machine without a GPU). `gpuevo bench` reports the
//! same measurement as JSON.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use gpuevo::config::Preset;
use gpuevo::gpu::GpuContext;
use gpuevo::plume::{self, PlumeModel};

fn model(preset: &str, frames: u32) -> PlumeModel {
    let mut p =
        Preset::builtin(gpuevo::config::PresetKind::from_name(preset).expect("a built-in preset"))
            .unwrap();
    p.plume.frames = frames;
    PlumeModel::new(&p, 42)
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("plume_generate");
    g.sample_size(10);
    for preset in ["low", "high"] {
        let m = model(preset, 600);
        g.throughput(Throughput::Elements(m.frames() as u64));
        g.bench_function(format!("cpu/{preset}/600_frames"), |b| {
            b.iter(|| plume::cpu::generate(&m, |_| {}));
        });
    }
    let ctx = GpuContext::new(true).unwrap_or_else(|e| {
        // one clear message, no panic trace: the GPU rows are part of the bench
        eprintln!("the plume bench needs a wgpu adapter (a software one is enough): {e}");
        std::process::exit(1)
    });
    eprintln!("GPU rows on {}", ctx.describe());
    for preset in ["low", "high"] {
        let m = model(preset, 60);
        g.throughput(Throughput::Elements(m.frames() as u64));
        g.bench_function(format!("gpu/{preset}/60_frames"), |b| {
            b.iter(|| {
                let s = plume::gpu::generate(&ctx, &m, |_| {}).unwrap();
                ctx.wait().unwrap();
                s
            });
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

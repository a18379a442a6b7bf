//! The WGSL RNG equals the Rust RNG: the integer hash and the uniform float
//! bit for bit; the Irwin-Hall normal within 2e-6, because GPU compilers may
//! contract `(s - 2) * sqrt(3)` into a fused multiply-add (GL allows it; seen
//! on llvmpipe as a few-ulp difference).

use gpuevo::gpu::{layout_entry, shaders};
use gpuevo::rng;
use wgpu::util::DeviceExt;

use crate::common::gpu;

#[test]
fn wgsl_rng_matches_rust() {
    let ctx = gpu();
    let count = 4096u32;
    let (key, step, purpose) = (
        rng::key_from_seed(987_654_321),
        77u32,
        rng::purpose::FIL_WALK_X,
    );
    let layout = ctx
        .device
        .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: None,
            entries: &[
                layout_entry(0, wgpu::BufferBindingType::Uniform, false),
                layout_entry(
                    1,
                    wgpu::BufferBindingType::Storage { read_only: false },
                    false,
                ),
            ],
        });
    let k = shaders::rng_test();
    let pipe = ctx.pipeline(k.entry, &k.source, k.entry, &layout).unwrap();
    let params = ctx
        .device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: None,
            contents: bytemuck::cast_slice(&[key, step, purpose, count]),
            usage: wgpu::BufferUsages::UNIFORM,
        });
    let out = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: count as u64 * 16,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let bind = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &layout,
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: params.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: out.as_entire_binding(),
            },
        ],
    });
    ctx.scoped("rng test dispatch", || {
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            pass.set_pipeline(&pipe);
            pass.set_bind_group(0, &bind, &[]);
            pass.dispatch_workgroups(count.div_ceil(64), 1, 1);
        }
        ctx.queue.submit([enc.finish()]);
    })
    .unwrap();
    let bytes = ctx.download(&out, count as u64 * 16).unwrap();
    let got: &[[u32; 4]] = bytemuck::cast_slice(&bytes);
    for (i, g) in got.iter().enumerate() {
        let i = i as u32;
        let want = [
            rng::rand_u32(key, i, step, purpose),
            rng::uniform(key, i, step, purpose).to_bits(),
            rng::normal_approx(key, i, step, purpose).to_bits(),
            rng::hash32(i),
        ];
        assert_eq!(
            [g[0], g[1], g[3]],
            [want[0], want[1], want[3]],
            "entity {i}: GPU {g:x?} vs CPU {want:x?}"
        );
        let (zg, zc) = (f32::from_bits(g[2]), f32::from_bits(want[2]));
        assert!(
            (zg - zc).abs() <= 2e-6,
            "entity {i}: normal GPU {zg} vs CPU {zc}"
        );
    }
}

// rng_test: writes the RNG's outputs for entity = invocation index, so a
// test can compare them with src/rng.rs bit for bit.

struct RngTestParams {
    key: u32,
    step: u32,
    purpose: u32,
    count: u32,
}

@group(0) @binding(0) var<uniform> rp: RngTestParams;
@group(0) @binding(1) var<storage, read_write> rng_out: array<vec4<u32>>;

@compute @workgroup_size(WORKGROUP_SIZE)
fn rng_test(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= rp.count) {
        return;
    }
    rng_out[i] = vec4<u32>(
        rand_u32(rp.key, i, rp.step, rp.purpose),
        bitcast<u32>(rand_uniform(rp.key, i, rp.step, rp.purpose)),
        bitcast<u32>(rand_normal_approx(rp.key, i, rp.step, rp.purpose)),
        hash32(i),
    );
}

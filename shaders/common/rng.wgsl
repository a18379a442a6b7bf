// Counter-based RNG: twin of src/rng.rs (same hash, same float mapping).
// Every draw is a pure function of (key, entity, step, purpose); the
// purpose tags P_* are generated from rng::purpose::ALL.

fn hash32(x_in: u32) -> u32 {
    var x = x_in;
    x = x ^ (x >> 16u);
    x = x * 0x7feb352du;
    x = x ^ (x >> 15u);
    x = x * 0x846ca68bu;
    x = x ^ (x >> 16u);
    return x;
}

fn rand_u32(key: u32, entity: u32, step: u32, purpose: u32) -> u32 {
    var h = hash32(key);
    h = hash32(h ^ entity);
    h = hash32(h ^ step);
    return hash32(h ^ purpose);
}

fn rand_uniform(key: u32, entity: u32, step: u32, purpose: u32) -> f32 {
    return f32(rand_u32(key, entity, step, purpose) >> 8u) * (1.0 / 16777216.0);
}

fn rand_normal_approx(key: u32, entity: u32, step: u32, purpose: u32) -> f32 {
    let p = purpose * 4u;
    let s = rand_uniform(key, entity, step, p)
        + rand_uniform(key, entity, step, p + 1u)
        + rand_uniform(key, entity, step, p + 2u)
        + rand_uniform(key, entity, step, p + 3u);
    return (s - 2.0) * 1.7320508;
}

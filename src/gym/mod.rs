//! The plume world as a reinforcement-learning environment: N robots
//! stepped together, one call per step, on the CPU ([`world::VecWorld`],
//! behind the Python package's `gpuevo.gym`), the paper's strategies as
//! batched, stateful reference policies ([`policy`]), and an RGB frame of
//! the plume with the robots ([`render`]).
//!
//! The world is the one every controller lives in (`robot`): at step k a
//! robot senses frame k at its position (reading c, c_f, s1..s4), the
//! policy answers with an action, Q and O4 are counted at the sensing
//! position, then the robot moves (`robot::step::motors` and `act`:
//! kinematics, then the random toroid drawn from the run's stream). An
//! environment returns the observation after the sensing of step k and
//! takes the action of step k, so the CTRNN policy on its observations
//! computes exactly what `gpuevo eval` computes (tested bit for bit).
//!
//! Episodes are the paper's runs (T = `robot.steps` steps); episode m of
//! env i of N is run j = i + N m of the plan (start `eval::plan::start_of`
//! from the episode's key, toroid stream j, scenario 0 of the test set or
//! j mod 3 of the training set), so with N = runs the first episode of
//! env i is run i of `gpuevo eval --runs N --scenario test`.
//!
//! Files, in dependency order:
//! * [`exec`] — who runs a step's chunks (inline, rayon, a spin pool);
//! * [`world`] — the vector world, its options, rewards and results
//!   (`world::lanes`: its common step on SIMD lanes);
//! * [`policy`] — the CTRNN, moth and FSM policies;
//! * [`render`] — the RGB frame.

pub mod exec;
pub mod policy;
pub mod render;
pub mod world;

pub use policy::{ControllerPolicy, CtrnnPolicy};
pub use world::{ActionMode, Autoreset, GymOptions, RewardMode, VecWorld};

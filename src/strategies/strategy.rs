//! A strategy with its parameters ([`Strategy`]): what a command or an
//! analysis runs, and the factory of one [`Controller`] per run.

use super::controller::{Controller, StrategyKind};
use super::ctrnn::CtrnnController;
use super::fsm::{FsmHigh, FsmHighParams, FsmLow, FsmLowParams};
use super::moth::{Moth, MothParams};
use crate::ctrnn::Genome;
use crate::eval::EvalSetup;

/// A strategy and its parameters.
#[derive(Clone, Debug)]
pub enum Strategy {
    /// An evolved CTRNN.
    Ctrnn(Genome),
    Moth(MothParams),
    FsmLow(FsmLowParams),
    FsmHigh(FsmHighParams),
}

impl Strategy {
    /// The FSM `kind` (FSM-high for `FsmHigh`, FSM-low for every other kind)
    /// with `genes` (a parameter file's), or its built-in parameters.
    pub fn fsm(kind: StrategyKind, genes: Option<&[f32]>) -> Strategy {
        if kind == StrategyKind::FsmHigh {
            Strategy::FsmHigh(genes.map(FsmHighParams::from_genes).unwrap_or_default())
        } else {
            Strategy::FsmLow(genes.map(FsmLowParams::from_genes).unwrap_or_default())
        }
    }

    pub fn kind(&self) -> StrategyKind {
        match self {
            Strategy::Ctrnn(_) => StrategyKind::Ctrnn,
            Strategy::Moth(_) => StrategyKind::Moth,
            Strategy::FsmLow(_) => StrategyKind::FsmLow,
            Strategy::FsmHigh(_) => StrategyKind::FsmHigh,
        }
    }

    /// A fresh controller for one run in `setup`'s world.
    pub fn controller(&self, setup: &EvalSetup) -> Box<dyn Controller> {
        match self {
            Strategy::Ctrnn(g) => Box::new(CtrnnController::new(
                g,
                setup.robot_static(),
                setup.robot.cf_init,
            )),
            Strategy::Moth(p) => Box::new(Moth::new(*p)),
            Strategy::FsmLow(p) => Box::new(FsmLow::new(*p)),
            Strategy::FsmHigh(p) => Box::new(FsmHigh::new(*p)),
        }
    }
}

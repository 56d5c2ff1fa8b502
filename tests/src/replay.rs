//! The configurations `tests/firmware.rs` records under and the firmware replays under.

use firetrack_core::config::{Config, PredictorKind};

/// The default configuration, flying `kind`: the network (the default build) or the on-board
/// extrapolation (the firmware's `extrapolation` feature).
pub fn config(kind: PredictorKind) -> Config {
    let mut config = Config::default();
    config.predictor.kind = kind;
    config
}

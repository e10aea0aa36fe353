//! The policies shipped with tread, embedded in the binary, from `training/policies/` (each card
//! names the command that retrains it): SAC (RLC) and SLC for the paper's three robots, and SAC
//! for dynobench's four unicycles (on pose goals for `unicycle1_v0` and `unicycle2_v0`, on point
//! goals for `unicycle1_v1` and `_v2`, which cannot stop; see `docs/training.md`), and for the
//! Segway also `sac_terrain`, trained on generated terrain (roll and pitch in its input).

use crate::{PolicyError, PolicyModel};

macro_rules! shipped {
    ($($robot:literal, $folder:literal, [$($algo:literal),*];)*) => {
        /// `(robot, algorithm, card text, ONNX bytes)` of every shipped policy.
        pub const POLICIES: &[(&str, &str, &str, &[u8])] = &[$($(
            ($robot, $algo, include_str!(concat!("../../../training/policies/", $folder, "/", $algo, ".card.json")),
                include_bytes!(concat!("../../../training/policies/", $folder, "/", $algo, ".onnx"))),
        )*)*];
    };
}

shipped! {
    "first-order", "diff_drive_first_order", ["sac", "slc"];
    "second-order", "diff_drive_second_order", ["sac", "slc"];
    "segway", "segway_rmp440le", ["sac", "slc", "sac_terrain"];
    "unicycle1_v0", "unicycle1_v0", ["sac"];
    "unicycle1_v1", "unicycle1_v1", ["sac"];
    "unicycle1_v2", "unicycle1_v2", ["sac"];
    "unicycle2_v0", "unicycle2_v0", ["sac"];
}

/// The shipped policy `algo` (`sac`, `slc`, `sac_terrain`) of a built-in robot, if there is one.
///
/// # Errors
/// [`PolicyError::Card`] if the embedded card is malformed (a build defect).
pub fn policy(robot: &str, algo: &str) -> Option<Result<PolicyModel, PolicyError>> {
    POLICIES
        .iter()
        .find(|(r, a, _, _)| *r == robot && *a == algo)
        .map(|(r, a, card, onnx)| PolicyModel::from_bytes(card, onnx, &format!("shipped {r}/{a}")))
}

/// The shipped policy `algo` trained on this robot's model file (matched by its SHA-256), e.g.
/// the Segway's inside any scene that includes the Segway's file.
///
/// # Errors
/// As [`policy`].
pub fn for_robot(robot: &tread_systems::Robot, algo: &str) -> Option<Result<PolicyModel, PolicyError>> {
    POLICIES.iter().find_map(|(r, a, card, _)| {
        let matches = *a == algo && crate::Card::parse(card, r).is_ok_and(|c| c.robot.sha256 == robot.model_sha256);
        matches.then(|| policy(r, a).expect("listed"))
    })
}

/// The names of the shipped cards trained on this robot's model (`sac`, `slc`, …), in order.
pub fn names_for_robot(robot: &tread_systems::Robot) -> Vec<&'static str> {
    POLICIES
        .iter()
        .filter(|(r, _, card, _)| crate::Card::parse(card, r).is_ok_and(|c| c.robot.sha256 == robot.model_sha256))
        .map(|(_, a, _, _)| *a)
        .collect()
}

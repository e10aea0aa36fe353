//! [`FieldCostToGo`]: the one adaptor from a field's h\* to a planner's cost-to-go.

/// A field's cost-to-go h\* (m of path, or its cost-weighted length on a cost map) at a point.
pub trait FieldH: Send + Sync {
    /// h\* at (x, y).
    fn h(&self, x: f64, y: f64) -> f64;
}

/// A field's h\* as a planner's cost-to-go in seconds: h\* over the top speed. The one adaptor
/// for both fields ([`crate::MedialAxisCostToGo`], [`crate::CostFieldCostToGo`]).
#[derive(Debug, Clone)]
pub struct FieldCostToGo<F> {
    /// The field.
    pub field: std::sync::Arc<F>,
    /// Top speed (m/s).
    pub v_max_mps: f64,
}

impl<F: FieldH> tread_core::CostToGo for FieldCostToGo<F> {
    fn cost_to_go(&self, pose: &tread_core::Pose2) -> f64 {
        self.field.h(pose.x, pose.y) / self.v_max_mps
    }
}

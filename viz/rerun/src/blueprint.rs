//! The layout every recording opens with: a blueprint sent with the data, so the viewer does not
//! fall back on its heuristics (which split a run's entities over unrelated views, differently
//! from one load to the next).
//!
//! The blueprint is written with rerun's blueprint archetypes rather than `re_sdk::blueprint`'s
//! builders, because those give every view and container a random id: two recordings of the same
//! run would then differ. Here the ids are fixed per layout, and the blueprint's store id names
//! the layout, so the same run gives the same file and two layouts opened in one viewer do not
//! merge.

use re_sdk::external::re_log_types::BlueprintActivationCommand;
use re_sdk::{RecordingStream, RecordingStreamBuilder, RecordingStreamResult};
use re_sdk_types::archetypes::{SeriesLines, SeriesPoints};
use re_sdk_types::blueprint::archetypes::{
    ContainerBlueprint, PanelBlueprint, TimeAxis, TimePanelBlueprint, ViewBlueprint, ViewContents, ViewportBlueprint,
    VisualBounds2D,
};
use re_sdk_types::blueprint::components::{
    ActiveTab, AutoLayout, AutoViews, ContainerKind, IncludedContent, PanelState, PlayState, QueryExpression,
    RootContainer, RowShare, ViewClass,
};
use re_sdk_types::components::{InterpolationMode, Name};
use re_sdk_types::datatypes::{Bool, Float32, Range2D, TimeRange, TimeRangeBoundary, Uuid};

/// What a recording holds, which decides its layout.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Layout {
    /// The map has a medial axis and a local-goal field (a second 2D tab shows the field).
    pub field: bool,
    /// The run is in a MuJoCo scene (a 3D view beside the 2D one).
    pub scene: bool,
}

/// The 2D view's extent: `[x0, y0, x1, y1]` in metres of the world.
pub(crate) type Extent = [f64; 4];

// Fixed ids, one per view and container of the layouts (the viewer reads a view's or a
// container's UUID from its blueprint entity path).
const PLAN: u8 = 1;
const FIELD: u8 = 2;
const SCENE: u8 = 3;
const COST: u8 = 4;
const TABS: u8 = 11;
const TOP: u8 = 12;
const ROOT: u8 = 13;

/// The UUID bytes of part `n` (a version-4 layout, fixed instead of random).
const fn uuid(n: u8) -> [u8; 16] {
    [0x72, 0x65, 0xa0, 0x00, 0, 0, 0x40, 0, 0x80, 0, 0, 0, 0, 0, 0, n]
}

fn uuid_text(n: u8) -> String {
    let b = uuid(n);
    let hex: String = b.iter().map(|x| format!("{x:02x}")).collect();
    format!("{}-{}-{}-{}-{}", &hex[0..8], &hex[8..12], &hex[12..16], &hex[16..20], &hex[20..32])
}

fn view_path(n: u8) -> String {
    format!("view/{}", uuid_text(n))
}

fn container_path(n: u8) -> String {
    format!("container/{}", uuid_text(n))
}

/// Entity paths of the 2D view (the data: [`crate::Recorder`]).
pub(crate) mod paths {
    /// The planar world, in metres; its transform turns y up on screen.
    pub const WORLD: &str = "world";
    /// The best cost over the iterations (and the planning time).
    pub const BEST_COST: &str = "stats/best_cost";
}

/// Sends the blueprint of `layout` to `rec`, as the default and active layout of tread's
/// recordings, with the 2D view framed on `extent`.
pub(crate) fn send(rec: &RecordingStream, layout: Layout, extent: Extent) -> RecordingStreamResult<()> {
    let id = format!(
        "tread-layout-{}{}",
        if layout.scene { "scene" } else { "map" },
        if layout.field { "-field" } else { "" }
    );
    let (bp, storage) = RecordingStreamBuilder::new("tread").recording_id(id).blueprint().memory()?;
    // the viewer recognises blueprint data by this timeline
    bp.set_time_sequence("blueprint", 0);

    let world = format!("/{}/**", paths::WORLD);
    view(&bp, PLAN, "2D", "plan", "/", &[world.as_str(), "- /world/field"])?;
    // y is flipped by the world's transform, so the view's y runs from the top of the map (-y1)
    let [x0, y0, x1, y1] = extent;
    let margin = 0.02 * (x1 - x0).max(y1 - y0);
    let bounds = Range2D { x_range: [x0 - margin, x1 + margin].into(), y_range: [-y1 - margin, -y0 + margin].into() };
    bp.log(format!("{}/VisualBounds2D", view_path(PLAN)), &VisualBounds2D::new(bounds))?;
    let mut tabs = vec![view_path(PLAN)];
    if layout.field {
        let shown = ["/world/map", "/world/field", "/world/medial_axis", "/world/goal"];
        view(&bp, FIELD, "2D", "local-goal field", "/", &shown)?;
        bp.log(format!("{}/VisualBounds2D", view_path(FIELD)), &VisualBounds2D::new(bounds))?;
        tabs.push(view_path(FIELD));
    }
    let tabs_arch =
        container(ContainerKind::Tabs, &tabs, &[]).with_active_tab(ActiveTab(view_path(PLAN).as_str().into()));
    bp.log(container_path(TABS), &tabs_arch)?;
    let top = if layout.scene {
        view(&bp, SCENE, "3D", "scene", "/world3d", &["$origin/**"])?;
        bp.log(
            container_path(TOP),
            &container(ContainerKind::Horizontal, &[container_path(TABS), view_path(SCENE)], &[]),
        )?;
        container_path(TOP)
    } else {
        container_path(TABS)
    };
    view(&bp, COST, "TimeSeries", "best cost", "/stats", &["$origin/**"])?;
    // the best cost as a red staircase with its points (the solution's colour)
    let red = crate::color(crate::SOLUTION);
    let defaults = format!("{}/defaults", view_path(COST));
    let lines = SeriesLines::new()
        .with_names(["best cost"])
        .with_colors([red])
        .with_widths([2.0])
        .with_interpolation_mode(InterpolationMode::StepAfter);
    bp.log(defaults.as_str(), &lines)?;
    bp.log(defaults.as_str(), &SeriesPoints::new().with_names(["best cost"]).with_colors([red]))?;
    // the whole run on the x axis, not a window around the cursor
    let whole = TimeRange { start: TimeRangeBoundary::Infinite, end: TimeRangeBoundary::Infinite };
    bp.log(format!("{}/TimeAxis", view_path(COST)), &TimeAxis::new().with_view_range(whole))?;
    bp.log(container_path(ROOT), &container(ContainerKind::Vertical, &[top, view_path(COST)], &[3.0, 1.0]))?;
    bp.log(
        "viewport",
        &ViewportBlueprint::new()
            .with_root_container(RootContainer(Uuid { bytes: uuid(ROOT) }))
            .with_auto_layout(AutoLayout(Bool(false)))
            .with_auto_views(AutoViews(Bool(false))),
    )?;
    bp.log("blueprint_panel", &PanelBlueprint::new().with_state(PanelState::Collapsed))?;
    bp.log("selection_panel", &PanelBlueprint::new().with_state(PanelState::Collapsed))?;
    // the time cursor follows the last iteration: the final tree and solution show on opening;
    // the panel is its one-line bar (the slider), which leaves the room to the views
    bp.log(
        "time_panel",
        &TimePanelBlueprint::new()
            .with_state(PanelState::Collapsed)
            .with_timeline("iteration")
            .with_play_state(PlayState::Following),
    )?;

    let msgs = storage.take();
    let Some(blueprint_id) = msgs.first().map(|m| m.store_id().clone()) else { return Ok(()) };
    rec.send_blueprint(msgs, BlueprintActivationCommand { blueprint_id, make_active: true, make_default: true });
    Ok(())
}

fn view(
    bp: &RecordingStream,
    n: u8,
    class: &str,
    name: &str,
    origin: &str,
    contents: &[&str],
) -> RecordingStreamResult<()> {
    let path = view_path(n);
    bp.log(format!("{path}/ViewContents"), &ViewContents::new(contents.iter().map(|q| QueryExpression((*q).into()))))?;
    bp.log(
        path,
        &ViewBlueprint::new(ViewClass(class.into())).with_display_name(Name(name.into())).with_space_origin(origin),
    )
}

fn container(kind: ContainerKind, contents: &[String], row_shares: &[f32]) -> ContainerBlueprint {
    let arch = ContainerBlueprint::new(kind).with_contents(contents.iter().map(|c| IncludedContent(c.as_str().into())));
    if row_shares.is_empty() {
        arch
    } else {
        arch.with_row_shares(row_shares.iter().map(|&s| RowShare(Float32(s))))
    }
}

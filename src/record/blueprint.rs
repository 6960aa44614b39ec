//! The layout a recording opens with: a 3D view per run, an event log, and one
//! time-series view per plot group.

use rerun::blueprint::{
    Blueprint, ContainerLike, Grid, Horizontal, Spatial3DView, TextLogView, TimePanel,
    TimeSeriesView, Vertical,
};

use super::SIM_TIMELINE;
use super::series::PLOT_GROUPS;

/// Builds the blueprint for a file holding the runs logged under `prefixes`
/// (e.g. `["rig"]`, or `["rig", "ideal"]` for two runs side by side).
///
/// Layout (left to right): a column with one 3D view per prefix (the robot, rope,
/// gantry, springs and force arrows of that run) above an event log; then a grid
/// of time-series views, one per entry of [`PLOT_GROUPS`] plus "other", each
/// holding that group's series of every prefix so that runs overlay. The time
/// panel starts on the `sim_time` timeline. Automatic views are off, so the file
/// opens in exactly this layout.
pub fn blueprint_for(prefixes: &[&str]) -> Blueprint {
    let mut left: Vec<ContainerLike> = prefixes
        .iter()
        .map(|prefix| {
            Spatial3DView::new(format!("{prefix}: 3D"))
                .with_origin(*prefix)
                .with_contents([
                    "+ $origin/**".to_owned(),
                    "- $origin/plots/**".to_owned(),
                    "- $origin/events/**".to_owned(),
                ])
                .into()
        })
        .collect();
    left.push(
        TextLogView::new("events")
            .with_contents(
                prefixes
                    .iter()
                    .map(|prefix| format!("+ /{prefix}/events/**")),
            )
            .into(),
    );
    let mut row_shares = vec![3.0_f32; prefixes.len()];
    row_shares.push(1.0);
    let left = Vertical::new(left).with_row_shares(row_shares);

    let mut plots: Vec<ContainerLike> = PLOT_GROUPS
        .iter()
        .map(|(group, title)| {
            TimeSeriesView::new(*title)
                .with_contents(
                    prefixes
                        .iter()
                        .map(|prefix| format!("+ /{prefix}/plots/{group}/**")),
                )
                .into()
        })
        .collect();
    let mut other = Vec::new();
    for prefix in prefixes {
        other.push(format!("+ /{prefix}/plots/**"));
        for (group, _) in PLOT_GROUPS {
            other.push(format!("- /{prefix}/plots/{group}/**"));
        }
    }
    plots.push(TimeSeriesView::new("other").with_contents(other).into());
    let plots = Grid::new(plots).with_grid_columns(2);

    Blueprint::new(Horizontal::new([left.into(), plots.into()]).with_column_shares([1.0, 1.2]))
        .with_auto_views(false)
        .with_auto_layout(false)
        .with_time_panel(TimePanel::new().with_timeline(SIM_TIMELINE))
}

//! The layout a recording opens with: a 3D view per run with a camera that
//! frames the rig, the plots grouped as a rig engineer reads them, and an event
//! log when there are events.
//!
//! rerun's Rust blueprint API (0.36) builds the containers and views but has
//! no setter for a view's properties (the 3D eye, a plot's legend). Those are
//! blueprint archetypes logged at `view/<id>/<Archetype>` in the blueprint
//! store, as rerun's Python API does; [`send_blueprint`] adds them to the
//! messages that [`Blueprint::send`] produces and sends the whole blueprint.

use rerun::blueprint::components::{Corner2D, LoopMode, PanelState};
use rerun::blueprint::{
    Blueprint, BlueprintActivation, BlueprintPanel, ContainerLike, Horizontal, SelectionPanel,
    Spatial3DView, TextLogView, TimePanel, TimeSeriesView, Vertical,
};
use rerun::external::re_log_types::LogMsg;
use rerun::external::re_sdk_types::blueprint::archetypes::{EyeControls3D, PlotLegend, TimeAxis};
use rerun::external::re_sdk_types::datatypes::{TimeInt, TimeRange, TimeRangeBoundary};
use rerun::{AsComponents, RecordingStream, RecordingStreamBuilder, SerializedComponentBatch};

use super::series::{PLOT_GROUPS, PlotColumn};
use super::{RecordError, SIM_TIMELINE};

/// Where the 3D view's camera starts, world frame (z up), m.
#[derive(Debug, Clone, PartialEq)]
pub struct Camera {
    /// The eye.
    pub eye_world_m: [f64; 3],
    /// The point it looks at (and orbits around).
    pub look_at_world_m: [f64; 3],
    /// Entity path below the run's prefix that the camera follows as it moves
    /// (e.g. `"gantry"`), keeping the framing; `None`: the camera stays put.
    pub follow: Option<String>,
}

/// What the blueprint shows.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Layout {
    /// The runs, by entity-path prefix (e.g. `["rig"]`, or `["rig", "ideal"]`).
    pub prefixes: Vec<String>,
    /// The plot groups (names of [`PLOT_GROUPS`]) that have data; views of the
    /// others are left out.
    pub groups: Vec<&'static str>,
    /// Whether there are series outside [`PLOT_GROUPS`] (a view "other").
    pub other: bool,
    /// Whether there are events (a text-log view).
    pub events: bool,
    /// The 3D view's initial camera; `None`: rerun's default (the scene's bounds).
    pub camera: Option<Camera>,
    /// The run's length, s: the plots open on [−[`LEGEND_MARGIN`] · T, T], so
    /// that the legends (top left) sit over the empty part left of t = 0.
    /// `None`: rerun's default range (all data; legends over the data).
    pub duration_s: Option<f64>,
    /// Title of the tensioner's plot (group [`super::series::SPRINGS`]) when
    /// the tensioner is not a spring pack, e.g. `"winch payout [m]"`; `None`:
    /// the group's title, "spring extension [m]".
    pub tensioner_title: Option<&'static str>,
}

/// Share of the run's length left empty before t = 0 in the plots, for the
/// legends.
pub const LEGEND_MARGIN: f64 = 0.4;

impl Layout {
    /// A layout with every plot group, no "other", no events, no camera.
    pub fn all_groups(prefixes: &[&str]) -> Layout {
        Layout {
            prefixes: prefixes.iter().map(|p| p.to_string()).collect(),
            groups: PLOT_GROUPS.iter().map(|g| g.name).collect(),
            ..Layout::default()
        }
    }
}

/// A view property: the blueprint entity below the view, and its components.
type Property = (String, Vec<SerializedComponentBatch>);

fn view_path(view: &ContainerLike) -> Option<String> {
    match view {
        ContainerLike::View(v) => Some(v.blueprint_path().to_string()),
        _ => None,
    }
}

fn property(view: &ContainerLike, archetype: &str, value: &dyn AsComponents) -> Option<Property> {
    let path = view_path(view)?;
    Some((
        format!("{}/{archetype}", path.trim_start_matches('/')),
        value.as_serialized_batches(),
    ))
}

/// Builds the blueprint of `layout` and the view properties it needs.
///
/// Layout, left to right: a column with one 3D view per prefix (the robot,
/// rope, gantry, springs and force arrows of that run; camera from
/// [`Layout::camera`]) above the event log (only with [`Layout::events`]);
/// a column of the force plots; a column of the rig-geometry, tracking and
/// power plots. Each plot holds that group's series of every prefix, so that
/// runs overlay; legends sit in the top-left corner. The time panel starts on
/// `sim_time` and does not loop. Automatic views are off, so the file opens in
/// exactly this layout.
pub fn blueprint_for(layout: &Layout) -> (Blueprint, Vec<Property>) {
    let mut properties = Vec::new();
    let mut left: Vec<ContainerLike> = Vec::new();
    for prefix in &layout.prefixes {
        let view: ContainerLike = Spatial3DView::new(format!("{prefix}: 3D"))
            .with_origin(prefix.as_str())
            .with_contents([
                "+ $origin/**".to_owned(),
                "- $origin/plots/**".to_owned(),
                "- $origin/events/**".to_owned(),
            ])
            .into();
        if let Some(camera) = &layout.camera {
            let f = |v: [f64; 3]| [v[0] as f32, v[1] as f32, v[2] as f32];
            let mut eye = EyeControls3D::new()
                .with_position(f(camera.eye_world_m))
                .with_look_target(f(camera.look_at_world_m))
                .with_eye_up([0.0, 0.0, 1.0]);
            if let Some(follow) = &camera.follow {
                eye = eye.with_tracking_entity(format!("/{prefix}/{follow}"));
            }
            properties.extend(property(&view, "EyeControls3D", &eye));
        }
        left.push(view);
    }
    let mut row_shares = vec![3.0_f32; layout.prefixes.len()];
    if layout.events {
        left.push(
            TextLogView::new("events")
                .with_contents(
                    layout
                        .prefixes
                        .iter()
                        .map(|prefix| format!("+ /{prefix}/events/**")),
                )
                .into(),
        );
        row_shares.push(1.0);
    }
    let left = Vertical::new(left).with_row_shares(row_shares);

    let legend = PlotLegend::new().with_corner(Corner2D::LeftTop);
    let time_axis = layout
        .duration_s
        .filter(|t| t.is_finite() && *t > 0.0)
        .map(|t| {
            let ns = |s: f64| TimeInt((s * 1e9).round() as i64);
            TimeAxis::new().with_view_range(
                rerun::external::re_sdk_types::blueprint::components::TimeRange(TimeRange {
                    start: TimeRangeBoundary::Absolute(ns(-LEGEND_MARGIN * t)),
                    end: TimeRangeBoundary::Absolute(ns(t)),
                }),
            )
        });
    let mut plot_view = |title: &str, contents: Vec<String>| -> ContainerLike {
        let view: ContainerLike = TimeSeriesView::new(title).with_contents(contents).into();
        properties.extend(property(&view, "PlotLegend", &legend));
        if let Some(axis) = &time_axis {
            properties.extend(property(&view, "TimeAxis", axis));
        }
        view
    };
    let mut columns: Vec<ContainerLike> = Vec::new();
    for column in [PlotColumn::Forces, PlotColumn::RigAndRobot] {
        let mut views: Vec<ContainerLike> = PLOT_GROUPS
            .iter()
            .filter(|g| g.column == column && layout.groups.contains(&g.name))
            .map(|g| {
                let title = match layout.tensioner_title {
                    Some(title) if g.name == super::series::SPRINGS => title,
                    _ => g.title,
                };
                plot_view(
                    title,
                    layout
                        .prefixes
                        .iter()
                        .map(|prefix| format!("+ /{prefix}/plots/{}/**", g.name))
                        .collect(),
                )
            })
            .collect();
        if column == PlotColumn::RigAndRobot && layout.other {
            let mut other = Vec::new();
            for prefix in &layout.prefixes {
                other.push(format!("+ /{prefix}/plots/**"));
                for g in PLOT_GROUPS {
                    other.push(format!("- /{prefix}/plots/{}/**", g.name));
                }
            }
            views.push(plot_view("other", other));
        }
        if !views.is_empty() {
            columns.push(Vertical::new(views).into());
        }
    }
    let mut shares = vec![1.3_f32];
    shares.extend(columns.iter().map(|_| 1.0_f32));
    let mut root = vec![left.into()];
    root.extend(columns);
    let blueprint = Blueprint::new(Horizontal::new(root).with_column_shares(shares))
        .with_auto_views(false)
        .with_auto_layout(false)
        .with_blueprint_panel(BlueprintPanel::new().with_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::new().with_state(PanelState::Collapsed))
        .with_time_panel(
            TimePanel::new()
                .with_timeline(SIM_TIMELINE)
                .with_loop_mode(LoopMode::Off)
                .with_state(PanelState::Collapsed),
        );
    (blueprint, properties)
}

/// Sends the blueprint of `layout` to `stream`, active and default, with its
/// view properties (see the module docs).
pub fn send_blueprint(
    stream: &RecordingStream,
    application_id: &rerun::ApplicationId,
    layout: &Layout,
) -> Result<(), RecordError> {
    let (blueprint, properties) = blueprint_for(layout);
    // Blueprint::send writes the blueprint store's messages into a stream; a
    // memory stream catches them.
    let (capture, storage) = RecordingStreamBuilder::new(application_id.clone()).memory()?;
    blueprint.send(
        &capture,
        BlueprintActivation {
            make_active: true,
            make_default: true,
        },
    )?;
    let mut messages = Vec::new();
    let mut activation = None;
    let mut blueprint_id = None;
    for message in storage.take() {
        match message {
            LogMsg::BlueprintActivationCommand(command) => activation = Some(command),
            message if message.store_id().kind() == rerun::StoreKind::Blueprint => {
                blueprint_id.get_or_insert_with(|| message.store_id().clone());
                messages.push(message);
            }
            _ => {}
        }
    }
    let (Some(activation), Some(blueprint_id)) = (activation, blueprint_id) else {
        return Err(RecordError::Blueprint(
            "rerun produced no blueprint store".to_owned(),
        ));
    };
    // The properties go into the same blueprint store, on the same timeline.
    let (props, props_storage) = RecordingStreamBuilder::new(application_id.clone())
        .recording_id(blueprint_id.recording_id().clone())
        .blueprint()
        .memory()?;
    props.set_time_sequence("blueprint", 0);
    for (path, batches) in properties {
        props.log_serialized_batches(path, false, batches)?;
    }
    messages.extend(
        props_storage
            .take()
            .into_iter()
            .filter(|m| matches!(m, LogMsg::ArrowMsg(..))),
    );
    stream.send_blueprint(messages, activation);
    Ok(())
}

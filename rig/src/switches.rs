//! The rig's imperfection switches (`[rig.switches]`), listed once.
//!
//! Every switch is one entry of the `rig_switches!` invocation below: its
//! `rig.switches` field (the scenario name), a short label, what turning it
//! off does, and where it is applied. From that one list come the
//! [`RigSwitches`] struct with its serde names, `Default` (every
//! imperfection present), [`RigSwitches::all_off`], the [`SWITCHES`] table
//! that `gap` ablates one by one, and the tables in `docs/rig-models.md` and
//! `docs/scenarios.md` ([`markdown_table`]; a test checks that the docs hold
//! it). Adding a switch is one entry here plus its effect where it is
//! applied.

use serde::{Deserialize, Serialize};

use crate::gantry::{FollowMode, GantryParams};
use crate::offload::OffloadKind;

/// One imperfection switch as listed in [`SWITCHES`].
#[derive(Debug, Clone, Copy)]
pub struct SwitchSpec {
    /// The `rig.switches` field, as written in a scenario.
    pub name: &'static str,
    /// A short label of the imperfection (the `gap` report's rows).
    pub label: &'static str,
    /// What the rig does with the switch off.
    pub when_off: &'static str,
    /// Where the switch is applied: a module of this crate, or the function
    /// of the coupled simulation that applies it outside this crate.
    pub applied_in: &'static str,
    /// Whether the switch is applied outside the rig crate (by the coupled
    /// simulation, which alone knows the robot).
    pub outside_rig: bool,
    get: fn(&RigSwitches) -> bool,
    set: fn(&mut RigSwitches, bool),
    matters: fn(&RigSwitches, &GantryParams, OffloadKind) -> bool,
}

impl SwitchSpec {
    /// The switch's value in `switches`.
    pub fn get(&self, switches: &RigSwitches) -> bool {
        (self.get)(switches)
    }

    /// Set the switch in `switches`.
    pub fn set(&self, switches: &mut RigSwitches, on: bool) {
        (self.set)(switches, on)
    }

    /// Whether turning the switch off can change a run of a rig with these
    /// `switches`, `gantry` and `offload` architecture (e.g. `operator_noise`
    /// needs an operator pushing a lagging gantry, the spring switches need
    /// springs, the winch's switches the active offload); `gap` skips an
    /// ablation that would repeat the rig run.
    pub fn matters(
        &self,
        switches: &RigSwitches,
        gantry: &GantryParams,
        offload: OffloadKind,
    ) -> bool {
        (self.matters)(switches, gantry, offload)
    }
}

/// Declares [`RigSwitches`] and [`SWITCHES`] from one list of switches.
macro_rules! rig_switches {
    ($(
        $(#[doc = $doc:literal])+
        $name:ident {
            label: $label:literal,
            when_off: $when_off:literal,
            applied_in: $applied_in:literal,
            outside_rig: $outside:literal
            $(, matters: $matters:expr)? $(,)?
        }
    ),+ $(,)?) => {
        /// Imperfection switches. Each defaults to `true` (the imperfection is
        /// present); turning one off removes exactly that effect. The fields
        /// are listed once, in [`SWITCHES`].
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields, default)]
        pub struct RigSwitches {
            $(
                $(#[doc = $doc])+
                pub $name: bool,
            )+
        }

        impl RigSwitches {
            /// Every switch set to `on`.
            pub const fn every(on: bool) -> RigSwitches {
                RigSwitches { $($name: on,)+ }
            }
        }

        /// Every switch, in the order of the docs and of `gap`'s ablations.
        pub const SWITCHES: &[SwitchSpec] = &[$(
            SwitchSpec {
                name: stringify!($name),
                label: $label,
                when_off: $when_off,
                applied_in: $applied_in,
                outside_rig: $outside,
                get: |s| s.$name,
                set: |s, on| s.$name = on,
                matters: rig_switches!(@matters $($matters)?),
            },
        )+];
    };
    (@matters) => { |_, _, _| true };
    (@matters $matters:expr) => { $matters };
}

rig_switches! {
    /// The spring force falls short of the required offload (117.2 N against
    /// 128.2 N in the paper). Off: the coupled simulation sets the pack's
    /// total force to the required offload with
    /// [`crate::spring::SpringParams::with_total_force_n`].
    spring_shortfall {
        label: "spring shortfall",
        when_off: "the coupled simulation sets the pack's total force to the required offload (`SpringParams::with_total_force_n`)",
        applied_in: "`offload_twin::sim::switches::spring_shortfall`",
        outside_rig: true,
        matters: |_, _, offload| matches!(offload, OffloadKind::Springs | OffloadKind::Ideal),
    },
    /// Linear trend of the spring force over the stroke. Off: flat force.
    spring_trend {
        label: "force trend over the stroke",
        when_off: "flat spring force over the stroke",
        applied_in: "`rig::system` (the spring law)",
        outside_rig: false,
        matters: |_, _, offload| offload == OffloadKind::Springs,
    },
    /// Direction-dependent friction band of the springs (and of the
    /// counterweight's pulley). Off: no band.
    spring_hysteresis {
        label: "spring friction band",
        when_off: "no spring (or counterweight pulley) friction band",
        applied_in: "`rig::system` (the spring law, the counterweight)",
        outside_rig: false,
        matters: |_, _, offload| matches!(offload, OffloadKind::Springs | OffloadKind::Counterweight),
    },
    /// Capstan friction at the routing bends and the PTFE exit. Off: μ = 0.
    guide_friction {
        label: "guide friction",
        when_off: "μ = 0 at all bends and the exit",
        applied_in: "`rig::system` (the guide)",
        outside_rig: false,
    },
    /// Elastic rope. Off: inextensible rope (length constraint while taut).
    rope_elasticity {
        label: "rope elasticity",
        when_off: "inextensible rope: a length constraint while taut (no stretch, slack still possible)",
        applied_in: "`rig::system` (the rope)",
        outside_rig: false,
    },
    /// The gantry lags the robot. Off: the guide exit is kept exactly above
    /// the attachment point.
    gantry_lag {
        label: "gantry lag",
        when_off: "the guide exit is kept exactly above the attachment",
        applied_in: "`rig::system` (the gantry)",
        outside_rig: false,
    },
    /// The operator pushes unsteadily (`gantry.mode = "operator"`): an
    /// Ornstein–Uhlenbeck velocity noise drawn from `sim.seed`
    /// (`gantry.operator.noise_std_mps`). Off: the noiseless operator.
    operator_noise {
        label: "operator push noise",
        when_off: "the operator pushes without noise (`gantry.operator.noise_std_mps` taken as 0)",
        applied_in: "`rig::system` (the gantry's operator)",
        outside_rig: false,
        matters: |s, gantry, offload| {
            gantry.mode == FollowMode::Operator && s.gantry_lag && offload != OffloadKind::Ideal
        },
    },
    /// Parasitic mass: the coils' effective mass along the rope (the active
    /// winch's drum and rotor inertia, reflected to the rope) and the
    /// attachment hardware. Off: neither (a counterweight keeps its own mass).
    parasitic_mass {
        label: "parasitic mass",
        when_off: "no coil effective mass, and on the active rig no drum or rotor inertia (a numerical 1 g floor remains, `MASS_FLOOR_KG`), and no attachment hardware; a counterweight keeps its own mass but loses its pulley inertia",
        applied_in: "`rig::system` (the tensioner's mass), `rig::RigParams::attachment_mass_kg`",
        outside_rig: false,
    },
    /// The rope leaves the vertical when the robot is off-centre. Off: the
    /// force on the robot is always vertical.
    off_vertical {
        label: "off-vertical rope force",
        when_off: "the force on the robot is vertical, and the exit deflection adds no wrap",
        applied_in: "`rig::system` (the rope's direction)",
        outside_rig: false,
    },
    /// Noise of the active offload's load cell (`load_cell.noise_std_n`).
    /// Off: a noiseless reading.
    load_cell_noise {
        label: "load-cell noise",
        when_off: "the load cell reads without noise",
        applied_in: "`rig::load_cell`",
        outside_rig: false,
        matters: |_, _, offload| offload == OffloadKind::Active,
    },
    /// Offset of the active offload's load cell (`load_cell.offset_n`).
    /// Off: no offset.
    load_cell_offset {
        label: "load-cell offset",
        when_off: "the load cell reads without offset",
        applied_in: "`rig::load_cell`",
        outside_rig: false,
        matters: |_, _, offload| offload == OffloadKind::Active,
    },
    /// Low-pass filter lag of the load cell's reading
    /// (`load_cell.filter_cutoff_hz`). Off: the raw reading.
    load_cell_filter {
        label: "load-cell filter lag",
        when_off: "the controller reads the unfiltered load cell",
        applied_in: "`rig::load_cell`",
        outside_rig: false,
        matters: |_, _, offload| offload == OffloadKind::Active,
    },
    /// Delay from the tension controller's sample to the motor
    /// (`tension_control.delay_s`). Off: no delay (the loop's sampling
    /// remains).
    control_delay {
        label: "control loop delay",
        when_off: "the command reaches the motor at its sample (the sampling at `tension_control.loop_rate_hz` remains)",
        applied_in: "`rig::tension_control`",
        outside_rig: false,
        matters: |_, _, offload| offload == OffloadKind::Active,
    },
    /// The motor's current loop lags the torque command
    /// (`winch.current_loop_bandwidth_hz`). Off: the torque is the command.
    current_loop_lag {
        label: "motor current-loop lag",
        when_off: "the motor's torque is the command, without lag",
        applied_in: "`rig::winch` (via `rig::system`)",
        outside_rig: false,
        matters: |_, _, offload| offload == OffloadKind::Active,
    },
    /// The motor's torque and speed limits (`winch.peak_torque_nm`,
    /// `winch.no_load_speed_radps`). Off: any torque at any speed.
    motor_saturation {
        label: "motor torque and speed limits",
        when_off: "the motor delivers any commanded torque at any speed",
        applied_in: "`rig::winch` (via `rig::system`)",
        outside_rig: false,
        matters: |_, _, offload| offload == OffloadKind::Active,
    },
    /// The legs feel Earth gravity: the rope lifts the base only, so every
    /// leg link weighs m·g_E and the leg gravity compensation works at g_E
    /// (paper, MDP). Off: the coupled simulation lifts every non-base link by
    /// an ideal force m_link·(g_E − g_target) at its centre of mass and
    /// compensates the legs at the target gravity. Not used by this crate.
    legs_feel_earth_gravity {
        label: "legs under Earth gravity",
        when_off: "the legs feel the target gravity: the coupled simulation lifts every non-base link by m_link·(g_E − g_target) at its centre of mass, compensates the legs at the target gravity, and scales the spring force to the base's share (m − m_legs)/m (see docs/simulation.md)",
        applied_in: "`offload_twin::sim::switches::legs_feel_earth_gravity`",
        outside_rig: true,
    },
}

impl Default for RigSwitches {
    fn default() -> Self {
        RigSwitches::every(true)
    }
}

impl RigSwitches {
    /// All imperfections off: the rig is ideal except for what the
    /// architecture itself implies.
    pub fn all_off() -> Self {
        RigSwitches::every(false)
    }

    /// The switch named `name` (a `rig.switches` field), if there is one.
    pub fn spec(name: &str) -> Option<&'static SwitchSpec> {
        SWITCHES.iter().find(|s| s.name == name)
    }
}

/// Marker lines around the generated switch table in the docs.
pub const DOCS_BEGIN: &str = "<!-- rig switches: generated from rig::switches::SWITCHES -->";
/// Marker line after the generated switch table in the docs.
pub const DOCS_END: &str = "<!-- end of rig switches -->";

/// The switch table of the docs (`docs/rig-models.md`, `docs/scenarios.md`),
/// one row per switch, as markdown, between [`DOCS_BEGIN`] and [`DOCS_END`].
pub fn markdown_table() -> String {
    let mut out = format!(
        "{DOCS_BEGIN}\n| switch (bool, default `true`) | imperfection | when `false` | applied in |\n| --- | --- | --- | --- |\n"
    );
    for s in SWITCHES {
        out.push_str(&format!(
            "| `{}` | {} | {} | {} |\n",
            s.name,
            s.label,
            s.when_off.replace('|', "\\|"),
            s.applied_in
        ));
    }
    out.push_str(DOCS_END);
    out.push('\n');
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_default_all_off_and_serde_names_agree() {
        let on = RigSwitches::default();
        let off = RigSwitches::all_off();
        for s in SWITCHES {
            assert!(s.get(&on), "{} is not on by default", s.name);
            assert!(!s.get(&off), "{} is not off in all_off", s.name);
            // Setting one switch changes exactly that field.
            let mut one = RigSwitches::default();
            s.set(&mut one, false);
            for other in SWITCHES {
                assert_eq!(other.get(&one), other.name != s.name, "{}", other.name);
            }
            assert_eq!(RigSwitches::spec(s.name).map(|x| x.name), Some(s.name));
        }
        // The serde names are the table's names, in its order.
        let text = toml::to_string(&on).expect("serializes");
        let keys: Vec<&str> = text
            .lines()
            .filter_map(|l| l.split_once(" = ").map(|(k, _)| k))
            .collect();
        let names: Vec<&str> = SWITCHES.iter().map(|s| s.name).collect();
        assert_eq!(keys, names);
        for s in SWITCHES {
            let parsed: RigSwitches =
                toml::from_str(&format!("{} = false\n", s.name)).expect("parses");
            let mut expected = RigSwitches::default();
            s.set(&mut expected, false);
            assert_eq!(parsed, expected, "{}", s.name);
        }
        // What each switch needs: an operator pushing a lagging gantry, the
        // springs, the winch.
        let passive = GantryParams::default();
        let operator = GantryParams {
            mode: FollowMode::Operator,
            ..GantryParams::default()
        };
        let winch = [
            "load_cell_noise",
            "load_cell_offset",
            "load_cell_filter",
            "control_delay",
            "current_loop_lag",
            "motor_saturation",
        ];
        for s in SWITCHES {
            let noise = s.name == "operator_noise";
            let springs_only = s.name == "spring_trend";
            let active_only = winch.contains(&s.name);
            assert_eq!(
                s.matters(&on, &passive, OffloadKind::Springs),
                !noise && !active_only,
                "{}",
                s.name
            );
            assert_eq!(
                s.matters(&on, &operator, OffloadKind::Springs),
                !active_only,
                "{}",
                s.name
            );
            assert_eq!(
                s.matters(&on, &operator, OffloadKind::Active),
                !springs_only && !["spring_shortfall", "spring_hysteresis"].contains(&s.name),
                "{}",
                s.name
            );
        }
        let operator_noise = RigSwitches::spec("operator_noise").expect("listed");
        let mut no_lag = RigSwitches::default();
        no_lag.gantry_lag = false;
        assert!(!operator_noise.matters(&no_lag, &operator, OffloadKind::Springs));
        let mut names_sorted = names.clone();
        names_sorted.sort_unstable();
        names_sorted.dedup();
        assert_eq!(names_sorted.len(), names.len(), "a name is listed twice");
    }

    #[test]
    fn the_docs_list_every_switch() {
        let table = markdown_table();
        for doc in ["rig-models.md", "scenarios.md"] {
            let path = format!("{}/../docs/{doc}", env!("CARGO_MANIFEST_DIR"));
            let text = std::fs::read_to_string(&path).expect("docs readable");
            assert!(
                text.contains(&table),
                "docs/{doc} does not hold the current switch table; replace the lines from \
                 `{DOCS_BEGIN}` to `{DOCS_END}` with:\n{table}"
            );
        }
    }
}

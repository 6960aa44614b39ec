//! The `[rig]` section of a scenario file: every component's parameters and the
//! imperfection switches ([`crate::switches`]), validated together.

use crate::counterweight::CounterweightParams;
use crate::error::{RigError, check_positive};
use crate::gantry::GantryParams;
use crate::guide::GuideParams;
use crate::load_cell::LoadCellParams;
pub use crate::offload::OffloadKind;
use crate::rope::RopeParams;
use crate::spring::SpringParams;
use crate::switches::RigSwitches;
use crate::tension_control::TensionControlParams;
use crate::winch::WinchParams;
use serde::{Deserialize, Serialize};

/// Where the guide exit sits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MountParams {
    /// Height of the PTFE guide exit above the attachment point at the start, m.
    /// Default 1.9 m (paper). Range (0, 20].
    pub mount_height_m: f64,
}

impl Default for MountParams {
    fn default() -> Self {
        Self {
            mount_height_m: 1.9,
        }
    }
}

impl MountParams {
    /// Check every field's range.
    pub fn validate(&self) -> Result<(), RigError> {
        check_positive("mount.mount_height_m", self.mount_height_m, 20.0)
    }
}

/// The whole rig's parameters: the `[rig]` section of a scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct RigParams {
    /// Offload architecture: `"springs"` (default, paper), `"counterweight"`,
    /// `"active"` (a force-controlled winch) or `"ideal"`.
    pub offload: OffloadKind,
    /// The constant-force spring pack.
    pub spring: SpringParams,
    /// The counterweight (used when `offload = "counterweight"`).
    pub counterweight: CounterweightParams,
    /// The winch (used when `offload = "active"`).
    pub winch: WinchParams,
    /// The load cell (used when `offload = "active"`).
    pub load_cell: LoadCellParams,
    /// The tension controller (used when `offload = "active"`).
    pub tension_control: TensionControlParams,
    /// The Dyneema rope.
    pub rope: RopeParams,
    /// Routing bends and PTFE guide.
    pub guide: GuideParams,
    /// Where the guide exit sits.
    pub mount: MountParams,
    /// The wheeled gantry.
    pub gantry: GantryParams,
    /// Imperfection switches.
    pub switches: RigSwitches,
}

impl RigParams {
    /// Check every component's parameters and their consistency.
    pub fn validate(&self) -> Result<(), RigError> {
        self.spring.validate()?;
        self.counterweight.validate()?;
        self.winch.validate()?;
        self.load_cell.validate()?;
        self.tension_control.validate()?;
        self.rope.validate()?;
        self.guide.validate()?;
        self.mount.validate()?;
        self.gantry.validate()?;
        if self.offload == OffloadKind::Springs
            && self.guide.route_length_m <= self.spring.max_extension_m
        {
            return Err(RigError::Inconsistent {
                field: "guide.route_length_m".into(),
                reason: format!(
                    "{} m must exceed spring.max_extension_m = {} m (the springs stay inside the extrusion)",
                    self.guide.route_length_m, self.spring.max_extension_m
                ),
            });
        }
        Ok(())
    }

    /// Mass of the attachment hardware that the coupled simulation adds to the
    /// robot's base, kg (0 when `switches.parasitic_mass` is off or the
    /// offload is ideal).
    pub fn attachment_mass_kg(&self) -> f64 {
        if self.switches.parasitic_mass && self.offload != OffloadKind::Ideal {
            self.rope.attachment_mass_kg
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        RigParams::default().validate().expect("defaults valid");
    }

    #[test]
    fn error_names_dotted_path_value_and_range() {
        let mut params = RigParams::default();
        params.spring.coil_count = 0;
        let message = params
            .validate()
            .expect_err("0 coils is invalid")
            .to_string();
        assert!(message.contains("spring.coil_count"), "{message}");
        assert!(message.contains('0'), "{message}");
        assert!(message.contains("allowed range [1, 16]"), "{message}");

        let mut params = RigParams::default();
        params.rope.ea_n = f64::NAN;
        let message = params
            .validate()
            .expect_err("NaN EA is invalid")
            .to_string();
        assert!(
            message.contains("rope.ea_n") && message.contains("NaN"),
            "{message}"
        );
    }

    #[test]
    fn toml_round_trip_and_unknown_fields_rejected() {
        let text =
            "offload = \"springs\"\n[spring]\ncoil_count = 3\n[gantry]\nmode = \"motorized\"\n";
        let params: RigParams = toml::from_str(text).expect("parses");
        assert_eq!(params.spring.coil_count, 3);
        assert_eq!(params.gantry.mode, crate::gantry::FollowMode::Motorized);
        assert_eq!(params.rope, RopeParams::default());
        let bad = "[spring]\ncoil_cont = 3\n";
        assert!(toml::from_str::<RigParams>(bad).is_err());
    }
}

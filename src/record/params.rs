//! How a recording draws what it logs: arrow scales, the spring bar, batching.

use serde::{Deserialize, Serialize};

use super::RecordError;

/// Constant drawing and batching settings of a [`super::Recorder`].
///
/// None of them change the logged numbers; they only set how forces are drawn as
/// arrows and how often buffered columns are handed to rerun.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RecorderParams {
    /// Force per metre of arrow length for the rope-tension arrow, N/m.
    /// Default 200 N/m, so the seed rig's 117.2 N offload draws as a 0.59 m arrow
    /// (about a third of the 1.9 m guide height). Range: finite, > 0.
    pub tension_arrow_n_per_m: f64,

    /// Force per metre of arrow length for the horizontal error-force arrow
    /// F_ε,r, N/m. Default 20 N/m, so the paper's worst horizontal error
    /// (9.27 N at r = 0.15 m) draws as a 0.46 m arrow. Range: finite, > 0.
    pub radial_error_arrow_n_per_m: f64,

    /// Force per metre of arrow length for the vertical offload-error arrow
    /// (F_v − F_req), N/m. Default 50 N/m, so the ±20 N swing of the rig
    /// walk's offload error over a control period draws as at most a 0.4 m
    /// arrow. The arrow never reaches below the attachment: a shortfall
    /// (the missing lift pushes the robot down) ends at the attachment, a
    /// surplus starts there. Range: finite, > 0.
    pub offload_error_arrow_n_per_m: f64,

    /// Where the offload-error arrow stands, relative to the attachment, world
    /// frame, m. Default `[0.15, 0.0, 0.0]` (15 cm ahead of the attachment, so
    /// that the vertical arrow does not hide the rope and the tension arrow).
    /// Range: finite.
    pub offload_error_arrow_offset_m: [f64; 3],

    /// Where the top of the spring-extension bar is drawn, relative to the guide
    /// exit, in the world frame, m. Default `[0.0, 0.25, 0.0]` (a quarter metre to
    /// the left of the guide, so the bar does not hide the rope). Range: finite.
    pub spring_bar_offset_m: [f64; 3],

    /// Control steps buffered before the columns are sent to rerun, count.
    /// Default 1000 (20 s of simulation at the paper's 50 Hz control rate, about
    /// 1.5 MB of buffers for a 13-link robot): rerun's cost per chunk dominates
    /// small batches (measured: 15.5 µs of CPU per step at 250, 10.3 µs at 1000).
    /// Everything buffered is also sent on [`super::Recorder::finish`] and on
    /// drop (an error return or a panic unwinding), but not if the process is
    /// killed. Range: 1 ..= 100 000.
    pub flush_every_steps: usize,

    /// What the bar at `spring_bar_offset_m` draws: the tensioner's travel
    /// along the rope, named in the bar's label. Default `"spring
    /// extension"`; the coupled simulation names an active rig's `"winch
    /// payout"` and a counterweight's `"counterweight travel"`.
    pub tensioner_label: String,
}

impl Default for RecorderParams {
    fn default() -> Self {
        Self {
            tension_arrow_n_per_m: 200.0,
            radial_error_arrow_n_per_m: 20.0,
            offload_error_arrow_n_per_m: 50.0,
            offload_error_arrow_offset_m: [0.15, 0.0, 0.0],
            spring_bar_offset_m: [0.0, 0.25, 0.0],
            flush_every_steps: 1000,
            tensioner_label: "spring extension".to_owned(),
        }
    }
}

impl RecorderParams {
    /// Checks every field against its documented range.
    pub fn validate(&self) -> Result<(), RecordError> {
        positive("tension_arrow_n_per_m", self.tension_arrow_n_per_m)?;
        positive(
            "radial_error_arrow_n_per_m",
            self.radial_error_arrow_n_per_m,
        )?;
        positive(
            "offload_error_arrow_n_per_m",
            self.offload_error_arrow_n_per_m,
        )?;
        if !self
            .offload_error_arrow_offset_m
            .iter()
            .all(|v| v.is_finite())
        {
            return Err(RecordError::InvalidParam {
                name: "offload_error_arrow_offset_m",
                value: format!("{:?}", self.offload_error_arrow_offset_m),
                allowed: "three finite numbers",
            });
        }
        if !self.spring_bar_offset_m.iter().all(|v| v.is_finite()) {
            return Err(RecordError::InvalidParam {
                name: "spring_bar_offset_m",
                value: format!("{:?}", self.spring_bar_offset_m),
                allowed: "three finite numbers",
            });
        }
        if !(1..=100_000).contains(&self.flush_every_steps) {
            return Err(RecordError::InvalidParam {
                name: "flush_every_steps",
                value: self.flush_every_steps.to_string(),
                allowed: "1 ..= 100000",
            });
        }
        Ok(())
    }
}

fn positive(name: &'static str, value: f64) -> Result<(), RecordError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(RecordError::InvalidParam {
            name,
            value: value.to_string(),
            allowed: "finite and > 0",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        assert!(RecorderParams::default().validate().is_ok());
    }

    #[test]
    fn bad_values_name_the_field() {
        let params = RecorderParams {
            radial_error_arrow_n_per_m: 0.0,
            ..RecorderParams::default()
        };
        let message = params.validate().unwrap_err().to_string();
        assert!(message.contains("radial_error_arrow_n_per_m"), "{message}");

        let params = RecorderParams {
            flush_every_steps: 0,
            ..RecorderParams::default()
        };
        let message = params.validate().unwrap_err().to_string();
        assert!(message.contains("flush_every_steps"), "{message}");
    }

    #[test]
    fn unknown_fields_are_rejected() {
        let parsed: Result<RecorderParams, _> =
            serde_json::from_str(r#"{"tension_arrow_n_per_m": 100.0, "colour": 3}"#);
        assert!(parsed.is_err());
    }
}

//! Combining the output folders of the shards of one study into one.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::error::SweepError;
use super::results::{RESULTS_FILE, Results};
use super::runner::{Manifest, Shard};

/// What `merge` did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MergeReport {
    /// Folders read.
    pub inputs: Vec<PathBuf>,
    /// Runs in the whole study.
    pub study_runs: usize,
    /// Runs in the merged file (one row each).
    pub runs: usize,
    /// Of those, how many failed.
    pub failed: usize,
    /// Runs of the study that no folder has.
    pub missing: Vec<usize>,
    /// The merged results file.
    pub results: PathBuf,
}

/// Merge the sweep folders `dirs` (each with `sweep.json` and `results.csv`,
/// all of the same study) into `out`: one row per run, sorted by run id; a
/// run found more than once keeps its `ok` row, else the last one. The
/// merged `sweep.json` names the whole study (shard 0/1).
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<MergeReport, SweepError> {
    let Some(first_dir) = dirs.first() else {
        return Err(SweepError::Results {
            path: out.to_owned(),
            message: "merge needs at least one sweep folder".to_owned(),
        });
    };
    let first = Manifest::read(first_dir)?;
    let mut merged = Results {
        header: first.header(),
        rows: Vec::new(),
    };
    for dir in dirs {
        let manifest = Manifest::read(dir)?;
        // Only shards of one study, made the same way (version, study and
        // base files, overrides, axes), can be merged.
        if let Some(difference) = first.difference(&manifest, false) {
            return Err(SweepError::Mismatch {
                path: dir.join(super::runner::MANIFEST_FILE),
                message: format!(
                    "differs from {} in {difference} ({} first); only shards of one study \
                     made the same way can be merged",
                    first_dir.display(),
                    first_dir.display()
                ),
            });
        }
        let results = Results::read(&dir.join(RESULTS_FILE), manifest.params.len())?;
        if let Some(row) = results
            .rows
            .iter()
            .find(|r| !manifest.shard.contains(r.run_id))
        {
            return Err(SweepError::Mismatch {
                path: dir.join(RESULTS_FILE),
                message: format!(
                    "run {} does not belong to this folder's shard {}; the folder mixes shards",
                    row.run_id, manifest.shard
                ),
            });
        }
        merged.rows.extend(results.rows);
    }
    merged.rows = merged.latest_by_run();
    if let Some(row) = merged.rows.iter().find(|r| r.run_id >= first.run_count) {
        return Err(SweepError::Results {
            path: out.to_owned(),
            message: format!(
                "run_id {} is outside the study's {} runs",
                row.run_id, first.run_count
            ),
        });
    }
    let present: BTreeSet<usize> = merged.rows.iter().map(|r| r.run_id).collect();
    let missing: Vec<usize> = (0..first.run_count)
        .filter(|i| !present.contains(i))
        .collect();
    std::fs::create_dir_all(out).map_err(|source| SweepError::Io {
        path: out.to_owned(),
        source,
    })?;
    let results_path = out.join(RESULTS_FILE);
    merged.write(&results_path)?;
    Manifest {
        shard: Shard::default(),
        ..first.clone()
    }
    .write(out)?;
    Ok(MergeReport {
        inputs: dirs.to_vec(),
        study_runs: first.run_count,
        runs: merged.rows.len(),
        failed: merged.rows.iter().filter(|r| !r.is_ok()).count(),
        missing,
        results: results_path,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::figures::{Figure, Figures};
    use crate::sweep::runner::{PreparedRun, SweepOptions, prepare, run_sweep};
    use crate::sweep::study::Study;

    fn study() -> Study {
        Study::from_str(
            r#"
            base = "magnecko-moon-rig-walk"
            [[axis]]
            path = "rig.guide.friction_coefficient"
            range = { start = 0.0, stop = 0.2, count = 5 }
            "#,
            "mu.toml",
            "mu",
            None,
        )
        .unwrap()
    }

    fn fake(run: &PreparedRun) -> Result<Figures, String> {
        let mut f = Figures::nan();
        f.set(
            Figure::MeanPowerW,
            run.scenario.rig.guide.friction_coefficient,
        );
        Ok(f)
    }

    #[test]
    fn merged_shards_equal_the_whole_sweep() {
        let base = std::env::temp_dir().join(format!("offload-twin-merge-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&base);
        let s = study();
        let mut dirs = Vec::new();
        for k in 0..2 {
            let shard = Shard { index: k, count: 2 };
            let dir = base.join(format!("shard-{k}"));
            let runs = prepare(&s, shard, &[]).unwrap();
            let opts = SweepOptions {
                shard,
                ..SweepOptions::default()
            };
            run_sweep(&s, runs, &dir, &opts, fake).unwrap();
            dirs.push(dir);
        }
        let whole = base.join("whole");
        let runs = prepare(&s, Shard::default(), &[]).unwrap();
        run_sweep(&s, runs, &whole, &SweepOptions::default(), fake).unwrap();

        let report = merge(&dirs, &base.join("merged")).unwrap();
        assert_eq!((report.runs, report.failed), (5, 0));
        assert!(report.missing.is_empty());
        let merged = Results::read(&report.results, 1).unwrap();
        let mut expected = Results::read(&whole.join(RESULTS_FILE), 1).unwrap();
        expected.rows.sort_by_key(|r| r.run_id);
        assert_eq!(merged.rows, expected.rows);

        // One shard alone: the others' runs are reported missing.
        let report = merge(&dirs[..1], &base.join("half")).unwrap();
        assert_eq!(report.missing, vec![1, 3]);
    }

    #[test]
    fn merge_refuses_folders_of_different_studies() {
        let base =
            std::env::temp_dir().join(format!("offload-twin-merge-other-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&base);
        let s = study();
        let mut other = study();
        other.name = "other".to_owned();
        for (name, st) in [("a", &s), ("b", &other)] {
            let runs = prepare(st, Shard::default(), &[]).unwrap();
            run_sweep(st, runs, &base.join(name), &SweepOptions::default(), fake).unwrap();
        }
        let err = merge(&[base.join("a"), base.join("b")], &base.join("m")).unwrap_err();
        assert!(
            err.to_string().contains("only shards of one study"),
            "{err}"
        );
    }

    #[test]
    fn merge_refuses_shards_made_with_other_overrides() {
        let base = std::env::temp_dir().join(format!(
            "offload-twin-merge-overrides-{}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&base);
        let s = study();
        for (k, set) in [(0, "sim.duration_s=0.5"), (1, "sim.duration_s=0.6")] {
            let shard = Shard { index: k, count: 2 };
            let opts = SweepOptions {
                shard,
                overrides: vec![set.to_owned()],
                ..SweepOptions::default()
            };
            let runs = prepare(&s, shard, &opts.overrides).unwrap();
            run_sweep(&s, runs, &base.join(format!("s{k}")), &opts, fake).unwrap();
        }
        let err = merge(&[base.join("s0"), base.join("s1")], &base.join("m")).unwrap_err();
        assert!(matches!(err, SweepError::Mismatch { .. }), "{err}");
        assert!(err.to_string().contains("overrides"), "{err}");
        assert!(err.to_string().contains("sim.duration_s=0.6"), "{err}");
        assert!(!base.join("m").exists(), "nothing written");
    }
}

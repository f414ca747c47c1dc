//! Slurm job-array submission scripts (`shear-cell plan --format slurm`, `compactor plan
//! --format slurm`): independent tasks (sweep points, binders) as one array job, then a
//! final step that depends on the whole array (assemble, fit, report). The generated file is
//! a bash script that submits both with `sbatch` (the job scripts go in on stdin), so one
//! `bash FILE` on the login node queues the stage; nothing in it assumes one machine beyond
//! the shared working directory it `cd`s into.
use crate::files::FileError;

/// One stage as Slurm jobs.
#[derive(Debug, Clone)]
pub struct JobArray {
    /// Job name (letters, digits, `-_.`).
    pub name: String,
    /// Absolute working directory (shared by every node).
    pub workdir: String,
    /// Task ids, one array task each; `$TASK` in `task_command` is replaced by the task's id.
    pub tasks: Vec<String>,
    /// The command of one task, with `$TASK` where the id goes and `$CPUS` for the cpus.
    pub task_command: String,
    /// Commands run once after every task succeeded (one per line).
    pub final_commands: Vec<String>,
    pub cpus_per_task: u32,
    /// Wall-time limit per task, seconds.
    pub time_limit_s: u64,
    /// Folder for the Slurm logs (relative to `workdir`).
    pub log_dir: String,
}

/// `HH:MM:SS` for Slurm's `--time` (hours may exceed 24).
pub fn slurm_time(seconds: u64) -> String {
    format!(
        "{:02}:{:02}:{:02}",
        seconds / 3600,
        (seconds / 60) % 60,
        seconds % 60
    )
}

/// Wall-time limit of a task of `particle_steps`: at a conservative 1e6 particle-steps per
/// second per CPU (this machine does 2-5e6 on one core), twice that, at least 15 minutes.
/// A task that still runs out resumes from its checkpoint when resubmitted.
pub fn time_limit_s(particle_steps: f64, cpus: u32) -> u64 {
    let rate = 1e6 * cpus.max(1) as f64;
    ((2.0 * particle_steps / rate).ceil() as u64).max(900)
}

/// Write the script to `path` (atomically, executable) or print it.
pub fn emit(job: &JobArray, path: Option<&std::path::Path>) -> Result<(), FileError> {
    match path {
        Some(p) => {
            crate::files::atomic_write(p, job.script().as_bytes())?;
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(p, std::fs::Permissions::from_mode(0o755))
                .map_err(|e| FileError::new(p, e))?;
            eprintln!("wrote {} (submit with: bash {})", p.display(), p.display());
        }
        None => print!("{}", job.script()),
    }
    Ok(())
}

/// `--flag 'value'` for each flag with a value, quoted for bash (flags without one are left
/// out), e.g. `--config C --preset P --out O` of a stage's commands.
pub fn flags(pairs: &[(&str, Option<String>)]) -> String {
    pairs
        .iter()
        .filter_map(|(f, v)| v.as_ref().map(|v| format!("{f} {}", quote(v))))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Single-quote `s` for bash.
pub fn quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

impl JobArray {
    /// The submission script.
    pub fn script(&self) -> String {
        assert!(
            !self.tasks.is_empty(),
            "a job array needs at least one task"
        );
        let ids = self
            .tasks
            .iter()
            .map(|t| quote(t))
            .collect::<Vec<_>>()
            .join(" ");
        let task = self
            .task_command
            .replace("$TASK", "\"${TASKS[$SLURM_ARRAY_TASK_ID]}\"")
            .replace("$CPUS", "\"$SLURM_CPUS_PER_TASK\"");
        let header = |suffix: &str, array: bool| {
            let mut h = format!(
                "#!/bin/bash\n#SBATCH --job-name={name}{suffix}\n#SBATCH --cpus-per-task={cpus}\n#SBATCH --time={time}\n",
                name = self.name,
                cpus = if array { self.cpus_per_task } else { 1 },
                time = slurm_time(self.time_limit_s),
            );
            if array {
                h += &format!(
                    "#SBATCH --array=0-{}\n#SBATCH --output={}/{}-%A_%a.log\n",
                    self.tasks.len() - 1,
                    self.log_dir,
                    self.name
                );
            } else {
                h += &format!(
                    "#SBATCH --output={}/{}{suffix}-%j.log\n",
                    self.log_dir, self.name
                );
            }
            h + "set -euo pipefail\n"
        };
        format!(
            "#!/bin/bash\n\
             # Slurm submission of `{name}`: {n} independent array task(s), then one final step\n\
             # that starts only after all of them succeeded. Submit with: bash THIS_FILE\n\
             # Each task is resumable (a killed or timed-out task restarts from its checkpoint\n\
             # when resubmitted) and skips work already done with the same inputs.\n\
             set -euo pipefail\n\
             cd {wd}\n\
             mkdir -p {logs}\n\
             array=$(sbatch --parsable <<'SLURM_ARRAY'\n\
             {ha}TASKS=({ids})\n\
             cd {wd}\n\
             {task}\n\
             SLURM_ARRAY\n\
             )\n\
             array=${{array%%;*}}\n\
             final=$(sbatch --parsable --dependency=afterok:\"$array\" <<'SLURM_FINAL'\n\
             {hf}cd {wd}\n\
             {fin}\n\
             SLURM_FINAL\n\
             )\n\
             echo \"submitted {name}: array job $array ({n} tasks), final step ${{final%%;*}}\"\n",
            name = self.name,
            n = self.tasks.len(),
            wd = quote(&self.workdir),
            logs = quote(&self.log_dir),
            ha = header("", true),
            hf = header("-final", false),
            fin = self.final_commands.join("\n"),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn example() -> JobArray {
        JobArray {
            name: "fine-quick".into(),
            workdir: "/shared/run it".into(),
            tasks: vec!["p1".into(), "p'2".into(), "p3".into()],
            task_command: "./bin --threads $CPUS run --point $TASK".into(),
            final_commands: vec!["./bin run".into(), "make fit".into()],
            cpus_per_task: 2,
            time_limit_s: 3 * 3600 + 61,
            log_dir: "results/slurm".into(),
        }
    }

    #[test]
    fn flags_are_quoted_and_absent_ones_left_out() {
        let f = flags(&[
            ("--config", Some("my cfg.toml".into())),
            ("--preset", None),
            ("--out", Some("o".into())),
        ]);
        assert_eq!(f, "--config 'my cfg.toml' --out 'o'");
    }

    #[test]
    fn time_is_hours_minutes_seconds() {
        assert_eq!(slurm_time(3 * 3600 + 61), "03:01:01");
        assert_eq!(slurm_time(30 * 3600), "30:00:00");
    }

    #[test]
    fn script_has_one_task_per_id_and_a_dependent_final_step() {
        let s = example().script();
        assert!(s.contains("#SBATCH --array=0-2\n"));
        assert!(s.contains("TASKS=('p1' 'p'\\''2' 'p3')"));
        assert!(s.contains(
            "./bin --threads \"$SLURM_CPUS_PER_TASK\" run --point \"${TASKS[$SLURM_ARRAY_TASK_ID]}\""
        ));
        assert!(s.contains("--dependency=afterok:\"$array\""));
        assert!(s.contains("cd '/shared/run it'"));
        assert!(s.contains("#SBATCH --time=03:01:01"));
        assert!(s.contains("./bin run\nmake fit\n"));
    }

    /// The script parses as bash, and with a stand-in `sbatch` that runs each array task in
    /// turn (SLURM_ARRAY_TASK_ID = 0..n-1) the tasks see their own ids and the final step
    /// runs after them.
    #[test]
    fn script_runs_under_a_stand_in_sbatch() {
        let tmp = tempfile::tempdir().unwrap();
        let bin = tmp.path().join("bin");
        std::fs::create_dir(&bin).unwrap();
        let sbatch = bin.join("sbatch");
        std::fs::write(
            &sbatch,
            r#"#!/bin/bash
script=$(cat)
n=$(printf '%s\n' "$script" | sed -n 's/^#SBATCH --array=0-\([0-9]*\)$/\1/p')
if [ -n "$n" ]; then
  for i in $(seq 0 "$n"); do SLURM_ARRAY_TASK_ID=$i SLURM_CPUS_PER_TASK=2 bash -c "$script" || exit 1; done
  echo 101
else
  case "$*" in *afterok:101*) ;; *) echo "no dependency on the array: $*" >&2; exit 1;; esac
  bash -c "$script" || exit 1; echo 102
fi
"#,
        )
        .unwrap();
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&sbatch, std::fs::Permissions::from_mode(0o755)).unwrap();
        let log = tmp.path().join("log.txt");
        let job = JobArray {
            workdir: tmp.path().display().to_string(),
            task_command: format!("echo task $TASK cpus $CPUS >> {}", log.display()),
            final_commands: vec![format!("echo final >> {}", log.display())],
            log_dir: "logs".into(),
            ..example()
        };
        let script = tmp.path().join("submit.sh");
        std::fs::write(&script, job.script()).unwrap();
        let path = format!("{}:{}", bin.display(), std::env::var("PATH").unwrap());
        let out = std::process::Command::new("bash")
            .arg(&script)
            .env("PATH", path)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert_eq!(
            std::fs::read_to_string(&log).unwrap(),
            "task p1 cpus 2\ntask p'2 cpus 2\ntask p3 cpus 2\nfinal\n"
        );
        assert!(String::from_utf8_lossy(&out.stdout)
            .contains("array job 101 (3 tasks), final step 102"));
    }
}

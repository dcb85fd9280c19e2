//! `rlsuite plan --emit`: a Slurm job-array submission script or a GNU parallel command
//! line that computes a suite in shards into one cache and then merges them.
//!
//! Both run `rlsuite run SUITE --shard I/N --cache DIR` for every shard and then
//! `rlsuite run SUITE --cache DIR --merge N`, which computes nothing, fails naming any
//! shard whose repetitions are missing, and writes the report. A suite with adaptive
//! experiments or evaluation stages runs the shards several times ([`passes`]): each
//! pass finds what the one before computed in the cache and computes what it decides
//! (an adaptive experiment's next batch, [`crate::exec::adaptive`]; the evaluation
//! repetitions, [`crate::exec::evaluate`]).

use crate::suite::plan::Plan;
use std::path::Path;

/// What the emitted commands run.
#[derive(Clone, Debug)]
pub struct Emit<'a> {
    /// The suite file as given on the command line.
    pub suite: &'a str,
    /// The `--set` overrides, passed through.
    pub overrides: &'a [String],
    pub allow_large: bool,
    pub shards: u32,
    pub cache: &'a Path,
    /// The output folder of the merge (`None`: the default `reports/<name>/`).
    pub out: Option<&'a Path>,
    /// Worker threads of each shard.
    pub threads: u32,
}

/// Quote a word for a POSIX shell.
pub fn quote(s: &str) -> String {
    if !s.is_empty()
        && s.bytes()
            .all(|b| b.is_ascii_alphanumeric() || b"-_./=:,+@%".contains(&b))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

impl Emit<'_> {
    /// The suite and its overrides, quoted.
    fn suite_args(&self) -> String {
        let mut s = quote(self.suite);
        for o in self.overrides {
            s.push_str(" --set ");
            s.push_str(&quote(o));
        }
        if self.allow_large {
            s.push_str(" --allow-large");
        }
        s
    }

    fn cache(&self) -> String {
        quote(&self.cache.to_string_lossy())
    }

    fn merge_args(&self) -> String {
        let mut s = format!(
            "run {} --cache {} --merge {}",
            self.suite_args(),
            self.cache(),
            self.shards
        );
        if let Some(out) = self.out {
            s.push_str(" --out ");
            s.push_str(&quote(&out.to_string_lossy()));
        }
        s
    }

    /// A bash script that submits the shards as one job array and the merge as a job
    /// that starts when every array task has succeeded.
    pub fn slurm(&self, plan: &Plan) -> String {
        let (runs, steps) = plan.size();
        let name = quote(&format!("rlsuite-{}", plan.suite.name));
        let last = self.shards.saturating_sub(1);
        format!(
            r#"#!/usr/bin/env bash
# Submit {suite} to Slurm as a job array of {n} shards and a dependent merge job:
#   bash this-script.sh
# {runs} repetitions, {steps} environment steps, balanced by step count.
# Written by `rlsuite plan {suite_args} --emit slurm --shards {n}`.
#
# The cache folder {cache} must be on a file system every node sees; run from the
# folder the suite path is relative to. Site options (partition, account, time limit)
# go into RLSUITE_SBATCH_ARGS, e.g. RLSUITE_SBATCH_ARGS="--partition=short --time=1:00:00".
# A failed shard: `rlsuite status {suite_args} --cache {cache}` names it; rerun it with
# `rlsuite run {suite_args} --shard I/{n} --cache {cache}`, then the merge line below.
# The jobs run "${{RLSUITE:-rlsuite}}" (sbatch passes the environment on).
set -euo pipefail
SBATCH_ARGS="${{RLSUITE_SBATCH_ARGS:-}}"
mkdir -p logs

# shellcheck disable=SC2086
array=$(sbatch --parsable $SBATCH_ARGS --job-name={name}-shards --array=0-{last} \
  --cpus-per-task={threads} --output=logs/%x-%A_%a.out <<'EOF'
#!/usr/bin/env bash
exec "${{RLSUITE:-rlsuite}}" run {suite_args} --shard slurm --cache {cache} --threads {threads} --quiet
EOF
)
array=${{array%%;*}}
{second}
# shellcheck disable=SC2086
merge=$(sbatch --parsable $SBATCH_ARGS --job-name={name}-merge --dependency=afterok:$array \
  --cpus-per-task={threads} --output=logs/%x-%j.out <<'EOF'
#!/usr/bin/env bash
exec "${{RLSUITE:-rlsuite}}" {merge} --threads {threads} --quiet
EOF
)
echo "submitted shards: job array $array (0-{last}){second_note}; merge: job ${{merge%%;*}}"
"#,
            suite = self.suite,
            suite_args = self.suite_args(),
            n = self.shards,
            runs = runs,
            steps = crate::cli::group(steps),
            cache = self.cache(),
            name = name,
            last = last,
            threads = self.threads,
            merge = self.merge_args(),
            second_note = match passes(plan) {
                1 => String::new(),
                k => format!(", then {} more passes, each after the one before (later batches of adaptive experiments, evaluation stages)", k - 1),
            },
            second = (2..=passes(plan))
                .map(|pass| format!(
                    r#"
# Pass {pass}: the shards again, once the pass before has finished: each computes its share
# of what the repetitions before it decide (an adaptive experiment's next batch, an
# evaluation stage); the repetitions already computed come from the cache.
# shellcheck disable=SC2086
array=$(sbatch --parsable $SBATCH_ARGS --job-name={name}-pass{pass} --array=0-{last} --dependency=afterok:$array \
  --cpus-per-task={threads} --output=logs/%x-%A_%a.out <<'EOF'
#!/usr/bin/env bash
exec "${{RLSUITE:-rlsuite}}" run {suite_args} --shard slurm --cache {cache} --threads {threads} --quiet
EOF
)
array=${{array%%;*}}
"#,
                    name = name,
                    last = last,
                    threads = self.threads,
                    suite_args = self.suite_args(),
                    cache = self.cache(),
                ))
                .collect::<String>(),
        )
    }

    /// A GNU parallel command line (one job per shard on this machine; add
    /// `--sshlogin` for several machines sharing the cache folder) and the merge.
    /// The shards run [`passes`] times.
    pub fn parallel(&self, plan: &Plan) -> String {
        let shards = format!(
            "parallel --halt now,fail=1 rlsuite run {suite} --shard {{}}/{n} --cache {cache} --threads {threads} --quiet ::: $(seq 0 {last}) \\\n",
            suite = self.suite_args(),
            n = self.shards,
            cache = self.cache(),
            threads = self.threads,
            last = self.shards.saturating_sub(1),
        );
        let mut s = shards.clone();
        for _ in 1..passes(plan) {
            s.push_str("  && ");
            s.push_str(&shards);
        }
        s.push_str(&format!("  && rlsuite {}\n", self.merge_args()));
        s
    }
}

/// How many passes of the shard commands a plan needs: one, plus one per later batch of
/// its longest adaptive experiment (each batch depends on the tests of the one before),
/// plus one for evaluation stages (they depend on every tuning repetition).
pub fn passes(plan: &Plan) -> u32 {
    let batches = plan
        .experiments
        .iter()
        .filter_map(|e| e.adaptive.as_ref())
        .map(|a| crate::analysis::sequential::Design::new(a).looks() - 1)
        .max()
        .unwrap_or(0);
    1 + batches + u32::from(crate::exec::evaluate::has_stages(plan))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quotes_for_the_shell() {
        assert_eq!(quote("suites/a.yaml"), "suites/a.yaml");
        assert_eq!(quote("a b"), "'a b'");
        assert_eq!(quote("it's"), "'it'\\''s'");
        assert_eq!(quote(""), "''");
        assert_eq!(quote("$(rm -rf /)"), "'$(rm -rf /)'");
    }
}

"""Turn finished runs into the paper's tables (III, IV), figures (3-6) and a results README.

    python -m experiments.report --runs runs/paper --out results --legacy results/runs_legacy
    python -m experiments.report --runs results/runs --out results --legacy results/runs_legacy

The second reads the files `collect` (experiments/reproduce.py) copied into results/runs/, on a
checkout without runs/: the same tables and verdicts, but no curves of the trainings still under
way (their weights.csv is in runs/ only). The pages name the command that made them.

Inputs (one directory per run under --runs): ``<task>_<terrain>_<controller>/seed<seed>/``
with summary.json and weights.csv from training and ``eval/<tag>/`` (metrics.json,
episodes.csv, traces.csv) from evaluation; ``<tag>`` names the protocol, ``none`` (plain)
or ``no_torque`` (torque path removed), then any command and non-default eval seed (runs.py).
The MPC has eval directories only; its seeds are its evaluation seeds.

Outputs in --out: table3.csv/.md, table3_seeds.csv, table4.csv/.md, table4_seeds.csv, table_extra.csv/.md
(cells beyond the paper's tables, as the joint-PD baseline, when run), fig_tables.png,
fig3_w_pos.png, fig4_w_tau.png, fig5_dash_torque_weight_contacts.png,
fig6_no_torque_ablation.png, fig_action_std.png, runs.md (every run and evaluation with its
commit), claims.md (every comparison behind each verdict), sanity.md, progress.md and README.md
(one page: the verdict, the claims table, Tables III and IV one row per cell, linking the rest).
Missing runs are "not run" in the tables; a figure without data is skipped (and said so). Every
number in README.md is read from the run files. A report of smoke-scale runs is a pipeline
check: its README and console say so and give no claim verdicts (no claims.md).

Where things are:
    runs.py     loading the run files (the only module that reads them), seeds of a cell
    stats.py    95% t intervals (one sample, Welch, paired) and the verdict an interval gives
    marks.py    physics sanity marks (†) and their footnotes
    tables.py   Tables III and IV (mean ± interval, per seed), markdown and csv
    weights.py  mixing-weight curves and final weights from weights.csv
    traces.py   evaluation traces: flight phases, weight in contact vs in flight
    figures.py  figures 3-6
    claims.py   the paper's five claims and their verdicts
    progress.py how far the plan (experiments/plan.py) has got: progress.md
    summary.py  the README's first screen: the verdict sentence, the claims table, narrow tables
    readme.py   README.md and the pages it links (runs.md, claims.md, sanity.md, progress.md)
    legacy.py   the legacy-vs-now table of STATUS.md
    build.py    the pipeline and the command line
"""

from .build import build, main
from .claims import (CLAIM_TITLES, CONTACT_RATIO_MIN, W_TAU_ABOUT_ZERO, W_TAU_NONTRIVIAL, claim_contact,
                     claim_mpc_best, claim_no_torque, claim_proposed_beats_hybrid, claim_w_tau, verdict)
from .figures import plot_no_torque, plot_torque_contacts, plot_w_pos, plot_w_tau
from .runs import (LEGS, TASKS, TERRAINS, find_runs, load_all_traces, load_metrics, load_summaries, load_traces,
                   load_weights, parse_run_name, seed_table, seed_values)
from .stats import Interval, paired_interval, t_interval, welch_interval
from .tables import (PAPER_T3, PAPER_T4, T3_CONTROLLERS, make_table3, make_table4, metric, table3_markdown,
                     table4_markdown)
from .text import MISSING, NOT_RUN, fmt
from .traces import air_times_from_traces, contact_vs_flight, pick_agent, speed_over_seeds, trace_dt
from .weights import W_POS, W_TAU, final_weight, final_weights, weight_curves

__all__ = [
    "build", "main", "CLAIM_TITLES", "CONTACT_RATIO_MIN", "W_TAU_ABOUT_ZERO", "W_TAU_NONTRIVIAL", "claim_contact",
    "claim_mpc_best", "claim_no_torque", "claim_proposed_beats_hybrid", "claim_w_tau", "verdict", "plot_no_torque",
    "plot_torque_contacts", "plot_w_pos", "plot_w_tau", "LEGS", "TASKS", "TERRAINS", "find_runs", "load_all_traces",
    "load_metrics", "load_summaries", "load_traces", "load_weights", "parse_run_name", "seed_table", "seed_values",
    "Interval", "paired_interval", "t_interval", "welch_interval", "PAPER_T3", "PAPER_T4", "T3_CONTROLLERS",
    "make_table3", "make_table4", "metric", "table3_markdown", "table4_markdown", "MISSING", "NOT_RUN", "fmt",
    "air_times_from_traces", "contact_vs_flight", "pick_agent", "speed_over_seeds", "trace_dt", "W_POS", "W_TAU", "final_weight",
    "final_weights", "weight_curves",
]

"""Shared helpers of the minicolumn / grid-cell experiment scripts (``scripts/mcn_*.py``,
paper ``../shared/papers/003_f315cfbc06222fac.txt``): run a network while
collecting outputs, loop-closure evaluation (true within 5 m, pairs at least 20
frames apart), precision–recall figures, the PSIC-vs-PLC claim the MCN scripts share.
Not an experiment itself."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import verdict as V  # noqa: E402
from neurosim import eval as ev  # noqa: E402
from neurosim.network import build  # noqa: E402
from neurosim.spec import load_spec  # noqa: E402


def out_dir(arg: str | None, script: str) -> Path:
    d = Path(arg) if arg else ROOT / "results" / Path(script).stem
    d.mkdir(parents=True, exist_ok=True)
    return d


def run_collect(spec_path, overrides: dict, outputs: dict[str, str], steps=None, seed=0, net=None,
                desc="steps", before=None):
    """Build (or reuse) a network and run it, copying ``outputs`` ({key: 'group.port'})
    after every step. Returns (net, {key: list of arrays})."""
    from tqdm import tqdm
    if net is None:
        net = build(load_spec(spec_path, overrides), seed=seed)
    if before is not None:
        before(net)
    n = steps if steps is not None else net.default_steps()
    got = {k: [] for k in outputs}
    refs = {k: (net.groups[a.split(".")[0]], a.split(".")[1]) for k, a in outputs.items()}
    bar = tqdm(total=n, desc=desc, unit="step", mininterval=1.0)

    def on_step(_):
        for k, (g, port) in refs.items():
            got[k].append(g.out[port].copy())
        bar.update(1)

    net.run(n, on_step=on_step)
    bar.close()
    return net, got


def winners_list(winners, n_winners):
    return [np.asarray(w[:int(np.asarray(n).reshape(-1)[0])]) for w, n in zip(winners, n_winners)]


def loop_pairs(S, positions, radius=5.0, min_separation=20):
    """Scores and truth of the loop-closure candidates of one sequence: pairs
    (i, j) with i − j ≥ min_separation (lower triangle), true when the
    ground-truth positions are within ``radius``."""
    n = S.shape[0]
    i, j = np.tril_indices(n, -min_separation)
    p = np.asarray(positions, float)[:, :2]
    truth = np.hypot(*(p[i] - p[j]).T) <= radius
    return S[i, j], truth, (i, j)


def pr_all(scores, truth):
    order = np.argsort(-scores, kind="stable")
    tp = np.cumsum(truth[order])
    fp = np.cumsum(~truth[order])
    precision = tp / np.maximum(tp + fp, 1)
    recall = tp / max(int(truth.sum()), 1)
    return precision, recall


def summary(precision, recall) -> dict:
    return {"auc": ev.auc(precision, recall), "max_f1": ev.max_f1(precision, recall),
            "recall_at_100p": ev.recall_at_precision(precision, recall, 1.0)}


def plot_pr(curves: dict, path: Path, title: str):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(5, 4))
    for name, (p, r) in curves.items():
        ax.plot(r, p, label=name)
    ax.set_xlabel("recall")
    ax.set_ylabel("precision")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1.02)
    ax.set_title(title)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_matrices(mats: dict, path: Path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axs = plt.subplots(1, len(mats), figsize=(4 * len(mats), 4))
    for ax, (name, S) in zip(np.atleast_1d(axs), mats.items()):
        ax.imshow(S, cmap="viridis", interpolation="nearest")
        ax.set_title(name)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def psic_vs_plc_auc(plc_auc: float, psic_auc: float, setting: str = ""):
    """The claim of ../shared/papers/003_f315cfbc06222fac.txt sect. VI (Fig. 5) that
    the MCN benefits from the odometry: the precision–recall AUC of MCN-PSIC
    above MCN-PLC's on the same frames."""
    return V.Claim(f"AUC, MCN-PSIC vs MCN-PLC{setting}", psic_auc, "", V.HIGHER,
                   V.better_than(plc_auc, V.HIGHER, "MCN-PLC, same frames"),
                   '"the system ... can benefit from the additional odometry information"',
                   V.PAPERS["mcn"], "sect. VI, Fig. 5")

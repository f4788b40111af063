"""Train a next-view scorer on oracle labels (``vpp-label``): supervised, minutes on 2 cores.

``vpp-train-scorer --labels labels/ --out runs/scorer [--epochs 40]`` reads every ``.npz`` shard,
holds out the shards of every tenth part (by a hash of its id: parts, not states, are held out,
so the validation figure is on parts the network never saw), and fits the two heads of
``ScorerNet``: the gain of each reachable candidate and, where labelled, the views a greedy finish
still needs after it (squared errors), plus a ranking term of weight ``--listwise`` (default 1)
(ListNet: cross-entropy between the softmax of the labelled and of the predicted gains over the
reachable candidates, at a temperature of a tenth of the state's best gain), which weighs the
order of the few best candidates of every state alike, where the squared error is dominated by
the many near-zero gains of the end-game. It keeps the epoch with the lowest validation regret
(the gain the network's top reachable pick loses against the oracle's best, averaged over
states) and writes ``<out>/scorer.pt`` + ``scorer.json`` and ``progress.csv``.
"""

from __future__ import annotations

import argparse
import time
import zlib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from agents.cli_checks import HelpFormatter, add_version, check_output_dir, command_args
from agents.policies.candidates import CandidateViews
from agents.policies.scorer import GAIN_SCALE, SCORE_MODES, ScorerConfig, ScorerNet, save_scorer
from motorgen.export import atomic_write_csv

__all__ = ["LabelSet", "load_labels", "main", "train_scorer", "turned"]


@dataclass(frozen=True)
class LabelSet:
    """All states of some shards, stacked."""

    cloud: np.ndarray  # (N, n_points, 3) float32
    progress: np.ndarray  # (N, 2)
    gain: np.ndarray  # (N, K) [% points]
    reachable: np.ndarray  # (N, K) bool
    togo: np.ndarray  # (N, K), NaN where not labelled

    def __len__(self) -> int:
        return len(self.gain)

    def tensors(self, index: np.ndarray) -> tuple[torch.Tensor, ...]:
        return tuple(
            torch.as_tensor(a[index], dtype=torch.float32)
            for a in (self.cloud, self.progress, self.gain, self.reachable, self.togo)
        )


class LabelSetError(ValueError):
    """A label folder that does not make one training set."""


def _is_validation(motor_id: str) -> bool:
    return zlib.crc32(motor_id.encode()) % 10 == 0


def load_labels(folder: Path) -> tuple[LabelSet, LabelSet]:
    """(training, validation) states of every shard in ``folder``."""
    parts: dict[bool, list[dict[str, np.ndarray]]] = {False: [], True: []}
    for path in sorted(folder.glob("*.npz")):
        with np.load(path) as shard:
            arrays = {k: shard[k] for k in ("cloud", "progress", "gain", "reachable", "togo")}
            parts[_is_validation(str(shard["motor_id"][0]))].append(arrays)
    if not parts[False]:
        raise FileNotFoundError(f"{folder}: no training shards (*.npz); run vpp-label first")
    rows = sorted({p["cloud"].shape[1] for p in parts[False] + parts[True]})
    if len(rows) > 1:  # shards labelled with different n_points cannot be stacked
        raise LabelSetError(
            f"{folder}: shards with clouds of {rows} rows (labelled with different n_points); "
            "keep one labelling per folder"
        )

    def stack(items: list[dict[str, np.ndarray]]) -> LabelSet:
        keys = ("cloud", "progress", "gain", "reachable", "togo")
        return LabelSet(*(np.concatenate([i[k] for i in items]) for k in keys))

    return stack(parts[False]), stack(parts[True] or parts[False][:1])


def turned(
    batch: tuple[torch.Tensor, ...], steps: torch.Tensor, candidates: CandidateViews
) -> tuple[torch.Tensor, ...]:
    """The batch as if each part (with its jaws) lay turned by ``steps`` table steps.

    The table is round and the arm's candidates are table-relative, so a part turned by one
    table step shows candidate j what candidate j + 1 showed before (checked in the tests): the
    cloud turns about the table's axis and the labels roll. Every state so stands for twelve.
    """
    cloud, progress, gain, reachable, togo = batch
    angle = torch.deg2rad(steps.to(torch.float32) * candidates.turn_step_deg)
    c, s = torch.cos(angle), torch.sin(angle)
    zero, one = torch.zeros_like(c), torch.ones_like(c)
    R = torch.stack([c, -s, zero, s, c, zero, zero, zero, one], dim=1).reshape(-1, 3, 3)
    cloud = cloud @ R.transpose(1, 2)
    n_turns = candidates.n_turns
    index = (torch.arange(n_turns)[None, :] + steps[:, None]) % n_turns  # (B, T)

    def roll(values: torch.Tensor) -> torch.Tensor:
        shaped = values.reshape(len(values), -1, n_turns)
        return shaped.gather(2, index[:, None, :].expand_as(shaped)).reshape(values.shape)

    return cloud, progress, roll(gain), roll(reachable), roll(togo)


# the listwise term's temperature: this share of the state's best gain [% points], at least
# LISTWISE_MIN_T, so the target is as peaked at the end-game as after the first scan
LISTWISE_T = 0.1
LISTWISE_MIN_T = 0.05
# its weight by default: on the same labels (oracle + one DAgger round) it took the scorer from
# 9.05 to 8.15 scans on the returns suite and its validation regret from 3.99 to 3.41 % points
# (docs/results.md)
LISTWISE_WEIGHT = 1.0


def listwise_loss(gain_hat: torch.Tensor, gain: torch.Tensor, reachable: torch.Tensor
                  ) -> torch.Tensor:  # fmt: skip
    """Mean over states of the cross-entropy between softmax(gain / T) and softmax of the
    predicted gains at the same T, over the reachable candidates; gains in % points."""
    some = reachable.any(dim=1)  # a state without a reachable candidate ranks nothing
    gain_hat, gain, reachable = gain_hat[some], gain[some], reachable[some]
    masked = torch.where(reachable > 0, gain, torch.full_like(gain, -1.0))
    temperature = (LISTWISE_T * masked.max(dim=1, keepdim=True).values).clamp(min=LISTWISE_MIN_T)
    off = torch.full_like(gain, -torch.inf)
    target = torch.softmax(torch.where(reachable > 0, gain / temperature, off), dim=1)
    logits = torch.where(reachable > 0, gain_hat * GAIN_SCALE / temperature, off)
    log_q = torch.log_softmax(logits, dim=1)
    ce = -(target * torch.where(reachable > 0, log_q, torch.zeros_like(log_q))).sum(dim=1)
    return ce.mean()


def _loss(net: ScorerNet, batch: tuple[torch.Tensor, ...], listwise: float = 0.0
          ) -> torch.Tensor:  # fmt: skip
    cloud, progress, gain, reachable, togo = batch
    gain_hat, togo_hat = net(cloud, progress)
    gain_err = ((gain_hat - gain / GAIN_SCALE) ** 2 * reachable).sum() / reachable.sum().clamp(
        min=1
    )
    labelled = ~torch.isnan(togo)
    togo_err = ((togo_hat - torch.nan_to_num(togo)) ** 2 * labelled).sum() / labelled.sum().clamp(
        min=1
    )
    loss = gain_err + togo_err
    if listwise:
        loss = loss + listwise * listwise_loss(gain_hat, gain, reachable)
    return loss


def regret(net: ScorerNet, data: LabelSet) -> tuple[float, float]:
    """(mean gain lost by the top reachable pick vs the oracle's best [% points], share of states
    where the pick is the oracle's best). Gain is the immediate criterion: a lookahead ranking may
    give some up on purpose, so its regret is an upper bound on what it loses."""
    net.eval()
    with torch.no_grad():
        cloud, progress, gain, reachable, _ = data.tensors(np.arange(len(data)))
        s = net.rank(*net(cloud, progress))
    s = torch.where(reachable > 0, s, torch.full_like(s, -1e9))
    pick = s.argmax(dim=1)
    best = torch.where(reachable > 0, gain, torch.full_like(gain, -1.0)).max(dim=1).values
    got = gain.gather(1, pick[:, None])[:, 0]
    net.train()
    return float((best - got).mean()), float((got >= best - 1e-6).float().mean())


def train_scorer(
    labels: Path, out: Path, config: ScorerConfig, epochs: int = 40, seed: int = 0,
    batch_size: int = 64, lr: float = 1e-3, threads: int = 2, listwise: float = LISTWISE_WEIGHT,
) -> Path:  # fmt: skip
    """Fit a scorer (``listwise``: the ranking term's weight); returns the kept ``scorer.pt``."""
    torch.manual_seed(seed)
    torch.set_num_threads(threads)
    train_set, val_set = load_labels(labels)
    if train_set.cloud.shape[1] != config.n_points:
        raise LabelSetError(
            f"{labels}: the labels' clouds have {train_set.cloud.shape[1]} rows, the scorer's "
            f"n_points is {config.n_points} (vpp-label --n-points)"
        )
    net = ScorerNet(config)
    optimiser = torch.optim.Adam(net.parameters(), lr=lr)
    rng = np.random.default_rng(seed)
    rows, best = [], None
    for epoch in range(1, epochs + 1):
        t0 = time.perf_counter()
        order = rng.permutation(len(train_set))
        losses = []
        for start in range(0, len(order), batch_size):
            batch = train_set.tensors(order[start : start + batch_size])
            steps = torch.as_tensor(rng.integers(config.candidates.n_turns, size=len(batch[0])))
            loss = _loss(net, turned(batch, steps, config.candidates), listwise)
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            losses.append(loss.item())
        val_regret, val_hit = regret(net, val_set)
        row = {"epoch": epoch, "train_loss": float(np.mean(losses)), "val_regret_pct": val_regret,
               "val_best_pick": val_hit, "wall_s": time.perf_counter() - t0}  # fmt: skip
        rows.append(row)
        print(" ".join(f"{k}={v:.4g}" for k, v in row.items()), flush=True)
        if best is None or val_regret < best:
            best = val_regret
            extra = {"epoch": epoch, "val_regret_pct": val_regret, "val_best_pick": val_hit,
                     "train_states": len(train_set), "val_states": len(val_set),
                     "labels": str(labels), "listwise": listwise}  # fmt: skip
            save_scorer(net, out / "scorer.pt", extra)
    atomic_write_csv(out / "progress.csv", rows)
    return out / "scorer.pt"


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="vpp-train-scorer",
        description=__doc__.splitlines()[0],
        formatter_class=HelpFormatter,
    )
    add_version(p)
    p.add_argument("--labels", type=Path, required=True, help="folder of vpp-label shards")
    p.add_argument("--out", type=Path, required=True, help="run folder")
    p.add_argument("--epochs", type=int, default=40)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--score", default=ScorerConfig.score, choices=list(SCORE_MODES))
    p.add_argument("--threads", type=int, default=2, help="torch threads")
    p.add_argument(
        "--listwise",
        type=float,
        default=LISTWISE_WEIGHT,
        help="weight of the listwise ranking term (0: squared errors only)",
    )
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``vpp-train-scorer``; returns the exit status."""
    parser = _parser()
    args = parser.parse_args(argv)
    if not args.labels.is_dir():
        parser.error(f"--labels {args.labels}: no such folder")
    if args.epochs < 1:
        parser.error(f"--epochs {args.epochs} must be >= 1")
    if not 0.0 <= args.listwise < float("inf"):
        parser.error(f"--listwise {args.listwise} must be a finite weight >= 0")
    check_output_dir(parser, "--out", args.out)
    try:
        path = train_scorer(args.labels, args.out, ScorerConfig(score=args.score), args.epochs,
                            args.seed, threads=args.threads,
                            listwise=args.listwise)  # fmt: skip
    except (FileNotFoundError, LabelSetError) as exc:
        parser.error(str(exc))
    command = command_args(argv)
    print(f"vpp-train-scorer: wrote {path} ({command})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

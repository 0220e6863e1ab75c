"""generate_dataset: simulated demonstrations (section 5.2) plus DAgger rounds -> a CSV.

The paper's person drove the robot while inputs and the chosen (v, omega) were recorded every
0.5 s; here :mod:`follower_core.demonstrator` drives random scenarios
(:func:`follower_core.sim.random_scenario`) through :func:`follower_core.closed_loop.run_episode`,
with execution noise (Gaussian noise on the executed v and omega and random perturbation
segments) so that states off the expert's own path are visited; the label is always the clean
demonstrator output for the observed features. Then DAgger (Ross et al., 2011): train the
Table 1/2 networks on the aggregate, let the learned planner drive (mixed with the expert with
probability beta**round), label the visited states with the demonstrator, aggregate.

    generate_dataset --rows 5000 --dagger-rounds 4 --seed 0 --out demonstrations.csv

``--perturbations person,sonar_wide_beam --perturbed-fraction 0.3`` drives that fraction of the
random episodes in a world perturbed as the robustness benchmark perturbs it
(:mod:`follower_core.sim.perturbations`; the scenario seed, so the seeds kept apart from the
benchmark's, is the same); the episode table records which.
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from follower_core.closed_loop import (DEMONSTRATION_NOISE, NO_NOISE, ExecutionNoise, Policy,
                                       TIME_STEP, demonstrator_policy, run_episode)
from follower_core.datasets import (Dataset, DatasetWriter, concatenate, coverage_rows,
                                    episode_rows)
from follower_core.demonstrator import DemonstratorParams
from follower_core.evaluation_suite import GENERATION_MAX_EPISODES, GENERATION_SEED_STRIDE
from follower_core.planner_config import UNGUARDED
from follower_core.robot import RobotParams
from follower_core.sim import load_scenario, random_scenario

SHIPPED_TRAINING = ('env1', 'env2', 'env3', 'sudden_obstacle', 'transparent_obstacle',
                    'ball_behind_obstacle')
DAGGER_ROWS_FRACTION = 0.4     # rows gathered per DAgger round, fraction of --rows


@dataclasses.dataclass
class GenerationConfig:
    """Everything that determines a generated dataset (recorded in its sidecar)."""

    rows: int = 5000
    seed: int = 0
    dagger_rounds: int = 4
    dagger_rows: int = 0          # 0: DAGGER_ROWS_FRACTION * rows per round
    beta: float = 0.5             # expert share in DAgger round i is beta ** i
    include_shipped: bool = False
    coverage_rows: int = 0        # demonstrator-labelled rows over the whole input box
    noise: ExecutionNoise = DEMONSTRATION_NOISE
    train_epochs: int = 300       # for the intermediate DAgger models
    progress: bool = True
    workers: int = 1              # episodes run in parallel (the rows do not depend on it)
    # follower_core.sim.perturbations names; each random episode is perturbed with
    # probability perturbed_fraction, by one of them drawn uniformly (seeded by its index)
    perturbations: tuple[str, ...] = ()
    perturbed_fraction: float = 0.0


def scenario_for(index: int, seed: int) -> Any:
    """The index-th random training scenario: 1-4 obstacles, some glass, some sudden.

    Its scenario seed is ``seed * GENERATION_SEED_STRIDE + index`` with index below
    GENERATION_MAX_EPISODES, which keeps the benchmark's reserved random seeds
    (follower_core.evaluation_suite) out of every dataset.
    """
    if not 0 <= index < GENERATION_MAX_EPISODES:
        raise ValueError(f'a dataset has at most {GENERATION_MAX_EPISODES} episodes (index '
                         f'{index}); the seeds above are reserved for evaluation')
    rng = np.random.default_rng([seed, index, 7])
    scenario_seed = int(seed * GENERATION_SEED_STRIDE + index)
    return random_scenario(scenario_seed, n_obstacles=int(rng.integers(1, 5)),
                           ball_speed=float(rng.uniform(0.1, 0.18)),
                           glass_probability=0.2, sudden_probability=0.15)


def mixture_policy(expert: Policy, learner: Policy, beta: float,
                   rng: np.random.Generator) -> Policy:
    """DAgger's pi_i = beta pi* + (1 - beta) pi_hat: the expert acts with probability beta."""
    def policy(features: np.ndarray) -> tuple[float, float]:
        return expert(features) if rng.random() < beta else learner(features)
    return policy


def _bar(total: int, desc: str, enabled: bool) -> Any:
    from tqdm import tqdm
    return tqdm(total=total, desc=desc, unit='row', disable=None if enabled else True)


# What the worker processes of one collect() call need; set before the pool forks.
_JOB: dict[str, Any] = {}


def perturbation_for(index: int, config: GenerationConfig) -> str:
    """The perturbation of random episode ``index`` ('' none): drawn from its own seed."""
    if not config.perturbations or config.perturbed_fraction <= 0.0:
        return ''
    rng = np.random.default_rng([config.seed, index, 13])
    chosen = config.perturbations[int(rng.integers(len(config.perturbations)))]
    return chosen if rng.random() < config.perturbed_fraction else ''


def _episode(index: int) -> tuple[str, int, Any, str]:
    """Episode ``index`` of the current collect() call: (scenario name, seed, Episode,
    perturbation)."""
    from follower_core.sim.perturbations import perturb
    config, shipped = _JOB['config'], _JOB['shipped']
    perturbation = ''
    if shipped and index % 4 == 0:
        scenario = load_scenario(shipped[(index // 4) % len(shipped)])
        episode_seed = int(config.seed * 1000 + index)
    else:
        scenario = scenario_for(index, config.seed)
        episode_seed = scenario.seed
        perturbation = perturbation_for(index, config)
        scenario = perturb(scenario, perturbation)
    policy = _JOB['policy_factory'](np.random.default_rng([config.seed, index, 11]))
    episode = run_episode(scenario, policy, seed=episode_seed, labeler=_JOB['labeler'],
                          execution_noise=_JOB['noise'], robot=_JOB['robot'],
                          guard=UNGUARDED)   # the recipe's loop (docs/learning.md)
    return scenario.name, episode_seed, episode, perturbation


def _episodes(start_index: int, workers: int) -> Any:
    """Episodes start_index, start_index + 1, ... in order, ``workers`` at a time.

    A few episodes past the last one the caller takes are computed and dropped, so the
    dataset is the same for every number of workers.
    """
    if workers <= 1:
        index = start_index
        while True:
            yield _episode(index)
            index += 1
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor
    with ProcessPoolExecutor(max_workers=workers,
                             mp_context=multiprocessing.get_context('fork')) as pool:
        index = start_index
        while True:
            yield from pool.map(_episode, range(index, index + 2 * workers))
            index += 2 * workers


def collect(config: GenerationConfig, writer: DatasetWriter, target_rows: int, driver: str,
            policy_factory: Any, dagger_round: int, start_index: int, noise: ExecutionNoise,
            robot: RobotParams, labeler: Policy) -> tuple[Dataset, int]:
    """Run episodes until target_rows labelled rows; return them and the next scenario index."""
    X_parts, y_parts, episode_ids, steps = [], [], [], []
    index = start_index
    gathered = 0
    bar = _bar(target_rows, f'{driver} (round {dagger_round})', config.progress)
    _JOB.update(config=config, shipped=list(SHIPPED_TRAINING) if config.include_shipped else [],
                policy_factory=policy_factory, noise=noise, robot=robot, labeler=labeler)
    episodes = _episodes(start_index, config.workers)
    try:
        while gathered < target_rows:
            name, episode_seed, episode, perturbation = next(episodes)
            X, y = episode_rows(episode)
            writer.add(X, y, scenario=name, seed=episode_seed, round=dagger_round,
                       driver=driver, collisions=episode.collision_count,
                       **({'perturbation': perturbation} if perturbation else {}))
            X_parts.append(X)
            y_parts.append(y)
            episode_ids.append(np.full(X.shape[0], index))
            steps.append(np.arange(X.shape[0]))
            gathered += X.shape[0]
            index += 1
            bar.update(X.shape[0])
    finally:
        episodes.close()
        bar.close()
    return Dataset(np.concatenate(X_parts), np.concatenate(y_parts),
                   np.concatenate(episode_ids), np.concatenate(steps)), index


def generate(config: GenerationConfig, out: Path, command_line: list[str] | None = None,
             robot: RobotParams | None = None) -> Dataset:
    """Demonstrations plus DAgger rounds written to ``out`` (CSV and sidecar); returns them."""
    from follower_core.closed_loop import model_policy
    from follower_core.learning import train_planner

    if config.rows < 1 or config.dagger_rounds < 0 or not 0.0 <= config.beta <= 1.0:
        raise ValueError('need rows >= 1, dagger_rounds >= 0 and 0 <= beta <= 1')
    from follower_core.sim.perturbations import PERTURBATIONS
    unknown = [name for name in config.perturbations if name not in PERTURBATIONS]
    if unknown or not 0.0 <= config.perturbed_fraction <= 1.0:
        raise ValueError(f'perturbations must be of {sorted(PERTURBATIONS)} (got {unknown}) '
                         f'and the perturbed fraction in 0..1 (got '
                         f'{config.perturbed_fraction})')
    robot = robot or RobotParams()
    params = DemonstratorParams()
    expert = demonstrator_policy(params)
    writer = DatasetWriter(out)
    started = time.perf_counter()
    aggregate, index = collect(config, writer, config.rows, 'demonstrator',
                               lambda rng: expert, 0, 0, config.noise, robot, expert)
    per_round = config.dagger_rows or max(1, int(math.ceil(DAGGER_ROWS_FRACTION * config.rows)))
    rounds = []
    for dagger_round in range(1, config.dagger_rounds + 1):
        model, report = train_planner(aggregate.X, aggregate.y[:, 0], aggregate.y[:, 1],
                                      seed=config.seed + dagger_round,
                                      epochs=config.train_epochs, progress=config.progress,
                                      dataset=f'DAgger round {dagger_round} aggregate')
        learner = model_policy(model)
        beta = config.beta ** dagger_round
        new, index = collect(
            config, writer, per_round, 'dagger', lambda rng: mixture_policy(expert, learner,
                                                                            beta, rng),
            dagger_round, index, NO_NOISE, robot, expert)
        rounds.append({'round': dagger_round, 'beta': beta, 'rows': new.rows,
                       'val_loss': {name: report.best_val_loss(name) for name in ('v', 'omega')}})
        aggregate = concatenate([aggregate, new])
    if config.coverage_rows:
        # After DAgger, so the rounds' own models are trained on driving data only.
        X, y = coverage_rows(config.coverage_rows, config.seed, params)
        writer.add(X, y, scenario='coverage', seed=config.seed, round=config.dagger_rounds + 1,
                   driver='coverage: sampled inputs, demonstrator labels', sequence=False)
        aggregate = concatenate([aggregate, Dataset(X, y, np.full(X.shape[0], index),
                                                    np.arange(X.shape[0]))])
    metadata = {
        'source': 'simulation: follower_core.demonstrator through follower_core.closed_loop',
        'generator': 'follower_planner generate_dataset',
        'command_line': command_line if command_line is not None else sys.argv,
        'config': {**{key: value for key, value in dataclasses.asdict(config).items()
                      if key not in ('noise', 'progress', 'workers')
                      # unperturbed: the sidecar of the shipped dataset, unchanged
                      and not (key in ('perturbations', 'perturbed_fraction')
                               and not config.perturbations)},
                   'execution_noise': dataclasses.asdict(config.noise),
                   'dagger_rows_per_round': per_round},
        'dagger_rounds': rounds,
        'demonstrator': dataclasses.asdict(params),
        'robot': dataclasses.asdict(robot),
        'time_step_s': TIME_STEP,
        'label': 'clean demonstrator output for the observed features (never the noisy '
                 'executed command)',
        'generation_seconds': round(time.perf_counter() - started, 1),
    }
    writer.write(metadata)
    return aggregate


def build_parser() -> argparse.ArgumentParser:
    """Command-line options (shared with train_planner --from-scratch)."""
    parser = argparse.ArgumentParser(
        prog='generate_dataset', description='Simulated demonstrations plus DAgger rounds '
        'written as a section 5.2 demonstration CSV with its sidecar.')
    add_generation_arguments(parser)
    parser.add_argument('--out', type=Path, required=True, help='CSV to write')
    return parser


def add_generation_arguments(parser: argparse.ArgumentParser) -> None:
    """The options that determine a dataset."""
    parser.add_argument('--rows', type=int, default=5000,
                        help='demonstrator rows before DAgger (paper: 5000)')
    parser.add_argument('--seed', type=int, default=0, help='seed of everything')
    parser.add_argument('--dagger-rounds', type=int, default=4,
                        help='DAgger rounds after the demonstrations (4: the shipped model)')
    parser.add_argument('--dagger-rows', type=int, default=0,
                        help=f'rows per DAgger round (0: {DAGGER_ROWS_FRACTION} x --rows)')
    parser.add_argument('--beta', type=float, default=0.5,
                        help='expert share in DAgger round i is beta**i (0..1)')
    parser.add_argument('--coverage-rows', type=int, default=0,
                        help='rows of sampled inputs labelled by the demonstrator, added '
                             'after DAgger so every input combination is covered (0: none)')
    parser.add_argument('--include-shipped', action='store_true',
                        help='also drive the shipped scenarios (every 4th episode)')
    parser.add_argument('--perturbations', default='',
                        help="comma-separated follower_core.sim.perturbations names ('all': "
                             'every one) for a fraction of the random episodes')
    parser.add_argument('--perturbed-fraction', type=float, default=0.0,
                        help='fraction of the random episodes perturbed (0..1)')
    parser.add_argument('--no-progress', action='store_true', help='no progress bars')
    parser.add_argument('--workers', type=int, default=1,
                        help='episodes run in parallel processes (same rows for any number)')


def config_from_args(args: argparse.Namespace) -> GenerationConfig:
    """GenerationConfig of parsed options."""
    return GenerationConfig(rows=args.rows, seed=args.seed, dagger_rounds=args.dagger_rounds,
                            dagger_rows=args.dagger_rows, beta=args.beta,
                            include_shipped=args.include_shipped,
                            coverage_rows=args.coverage_rows, progress=not args.no_progress,
                            workers=max(1, args.workers),
                            perturbations=_perturbation_names(args.perturbations),
                            perturbed_fraction=args.perturbed_fraction)


def _perturbation_names(text: str) -> tuple[str, ...]:
    if text.strip() == 'all':
        from follower_core.sim.perturbations import PERTURBATIONS
        return tuple(PERTURBATIONS)
    return tuple(name for name in (part.strip() for part in text.split(',')) if name)


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``generate_dataset``."""
    args = build_parser().parse_args(argv)
    try:
        dataset = generate(config_from_args(args), args.out,
                           command_line=['generate_dataset'] + list(
                               sys.argv[1:] if argv is None else argv))
    except ValueError as error:
        print(f'generate_dataset: {error}', file=sys.stderr)
        return 1
    print(f'wrote {dataset.rows} rows in {len(np.unique(dataset.episode))} episodes to '
          f'{args.out}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())

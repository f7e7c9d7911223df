"""Fitting: synthetic ground truth, default vs random, plausibility, locks, refits, budgets."""

from __future__ import annotations

import math

import numpy as np
import pytest

from herdstudio.core.errors import Cancelled, FitError, MaskError
from herdstudio.core.pose.fitting import fit_pose, measure_iou
from herdstudio.core.pose.kinematics import Placement, skeleton_2d
from herdstudio.core.pose.planar import PlanarChain
from herdstudio.core.pose.render import render_skeleton, skeleton_polygons
from herdstudio.core.pose.template_json import load_template

SPREAD = 20.0  # degrees: a plausible pose turns each joint at most this far from rest
TOLERANCE = 20.0  # degrees, on the picture-plane direction of what an observable joint turns
OBSERVABLE = 0.01  # a joint is observable if turning it by TOLERANCE changes 1% of the mask
HIDDEN = 0.6  # ...and at most 60% of the bones it moves are covered by other bones


def _random_pose(template, axis, rng):
    """In-plane angles within the limits and within SPREAD of rest, for every free joint."""
    chain = PlanarChain(template, axis)
    theta = np.zeros(len(template.names))
    for j in range(len(theta)):
        if chain.has_children[j] and chain.hi[j] > chain.lo[j]:
            lo = max(chain.lo[j], -math.radians(SPREAD))
            hi = min(chain.hi[j], math.radians(SPREAD))
            theta[j] = rng.uniform(lo, hi)
    return chain, theta


def _synthetic(name, seed, trial, axis="side"):
    template = load_template(name)
    rng = np.random.default_rng(seed)
    for _ in range(trial + 1):
        chain, theta = _random_pose(template, axis, rng)
        extent = np.abs(chain.positions(theta)).max()
        placement = Placement(300, 220, 170 / extent, bool(rng.integers(2)))
    mask = render_skeleton(template, chain.pose(theta), axis, placement, (440, 600))
    return template, chain, theta, placement, mask


def _direction_errors(template, chain, truth, fitted):
    """Picture-plane direction error (degrees) of every joint, left/right partners matched.

    A side view cannot tell the near leg from the far one, nor two legs that cross from
    two that touch and part, so each pair of mirror partners is compared both ways round
    and the better assignment is kept, joint by joint.
    """
    true_dir, fit_dir = chain.ancestors @ truth, chain.ancestors @ fitted

    def wrap(a):
        return np.degrees(np.remainder(a + np.pi, 2 * np.pi) - np.pi)

    error = wrap(fit_dir - true_dir)
    for a, joint in enumerate(template.joints):
        if joint.mirror and joint.name < joint.mirror:
            b = template.index(joint.mirror)
            crossed = (abs(wrap(fit_dir[b] - true_dir[a])), abs(wrap(fit_dir[a] - true_dir[b])))
            if sum(crossed) < abs(error[a]) + abs(error[b]):
                error[a], error[b] = crossed
    return error


def _observable(template, chain, theta, placement, mask, axis="side"):
    """Joints the mask shows: turning one by TOLERANCE (either way) changes at least
    OBSERVABLE of the mask, and at most HIDDEN of what it moves lies under other bones
    (a leg behind its partner or inside the body can take any pose the mask allows)."""
    from herdstudio.core.pose.render import draw_polygons

    polygons, bones = skeleton_polygons(template, skeleton_2d(template, chain.pose(theta), axis))
    placed = placement.apply(polygons)
    out = []
    for j in range(len(theta)):
        if not (chain.has_children[j] and chain.hi[j] > chain.lo[j]):
            continue
        moved = chain.ancestors[template.parents[bones], j] > 0
        mine, others = np.zeros(mask.shape, np.uint8), np.zeros(mask.shape, np.uint8)
        draw_polygons(mine, placed[moved])
        draw_polygons(others, placed[~moved])
        if np.count_nonzero(mine & others) > HIDDEN * np.count_nonzero(mine):
            continue
        changed = []
        for sign in (-1.0, 1.0):
            turned = theta.copy()
            turned[j] += sign * math.radians(TOLERANCE)
            drawn = render_skeleton(template, chain.pose(turned), axis, placement, mask.shape)
            changed.append(np.count_nonzero(drawn ^ mask) / mask.sum())
        if min(changed) >= OBSERVABLE:
            out.append(j)
    return out


@pytest.mark.parametrize("name", ["horse", "goose", "elephant", "quadruped"])
@pytest.mark.parametrize("trial", [0, 1])
def test_synthetic_ground_truth_is_recovered_from_rest(name, trial):
    template, chain, truth, placement, mask = _synthetic(name, seed=7, trial=trial)
    result = fit_pose(template, mask, axis="side", rng=0, budget=8000)
    assert result.iou >= 0.95
    fitted = np.array([math.radians(result.angles[n]) for n in template.names])
    errors = _direction_errors(template, chain, truth, fitted)
    observable = _observable(template, chain, truth, placement, mask)
    assert len(observable) >= 3  # the check below has something to check
    wrong = {
        template.names[j]: round(float(errors[j])) for j in observable if abs(errors[j]) > TOLERANCE
    }
    assert not wrong


def test_a_top_view_and_a_custom_axis_fit_too():
    for axis in ("top", (0.4, 0.5, 1.0)):
        template, _, _, _, mask = _synthetic("quadruped", seed=3, trial=0, axis=axis)
        assert fit_pose(template, mask, axis=axis, rng=0, budget=3000).iou >= 0.9


def test_default_beats_random_at_equal_budget():
    template, _, _, _, mask = _synthetic("horse", seed=11, trial=0)
    default = fit_pose(template, mask, rng=0, budget=1500)
    random = fit_pose(template, mask, method="random", rng=0, budget=1500)
    assert default.evaluations == random.evaluations == 1500
    assert default.iou > random.iou + 0.1


def test_default_beats_random_on_a_real_gallop_silhouette(shared_data):
    from herdstudio.core.project.disk.imageio import load_mask

    mask = load_mask(shared_data / "muybridge" / "gallop-horse-cutout" / "horse_07.png")
    template = load_template("horse")
    default = fit_pose(template, mask, rng=0, budget=2000)
    random = fit_pose(template, mask, method="random", rng=0, budget=2000)
    assert default.iou > 0.75
    assert default.iou > random.iou + 0.1


def test_limbs_the_silhouette_does_not_show_stay_at_rest():
    """Report Fig. 9: a horse without legs in its mask must not fold its legs to hide them."""
    template = load_template("horse")
    placement = Placement(300, 200, 100)
    polygons, drawn = skeleton_polygons(template, skeleton_2d(template, None, "side"))
    limb = np.array([_under_mirror(template, j) for j in drawn])
    from herdstudio.core.pose.render import draw_polygons

    canvas = np.zeros((420, 600), np.uint8)
    draw_polygons(canvas, placement.apply(polygons[~limb]))
    result = fit_pose(template, canvas > 0, rng=0, budget=3000)
    for name, angle in result.angles.items():
        if _under_mirror(template, template.index(name)):
            assert angle == pytest.approx(0.0, abs=1e-6), name


def _under_mirror(template, j):
    while j >= 0:
        if template.joints[j].mirror:
            return True
        j = int(template.parents[j])
    return False


def test_locked_joints_keep_their_rotation_and_a_refit_improves_on_its_start():
    template, chain, truth, placement, mask = _synthetic("quadruped", seed=5, trial=0)
    start = fit_pose(template, mask, rng=0, budget=1500)
    pose = dict(start.pose)
    pose["head"] = (math.cos(0.3), 0.0, 0.0, math.sin(0.3))  # 34 degrees about +z
    edited = measure_iou(template, pose, "side", start.placement, mask)
    refit = fit_pose(
        template,
        mask,
        init=pose,
        init_placement=start.placement,
        locked=["head"],
        rng=0,
        budget=800,
    )
    assert refit.pose["head"] == pytest.approx(pose["head"])
    assert refit.angles["head"] == pytest.approx(math.degrees(0.6))
    assert refit.iou > edited


def test_budget_progress_and_cancel():
    template, _, _, _, mask = _synthetic("goose", seed=2, trial=0)
    calls = []
    result = fit_pose(template, mask, rng=0, budget=400, progress=lambda d, t: calls.append(d))
    assert result.evaluations == 400
    assert calls and calls[-1] <= 400 and all(b > a for a, b in zip(calls, calls[1:], strict=False))

    def cancel(done, total):
        raise Cancelled("stop")

    with pytest.raises(Cancelled):
        fit_pose(template, mask, budget=1000, progress=cancel)


def test_results_are_reproducible_with_a_seed():
    template, _, _, _, mask = _synthetic("elephant", seed=4, trial=0)
    a = fit_pose(template, mask, rng=3, budget=600)
    b = fit_pose(template, mask, rng=3, budget=600)
    assert a.pose == b.pose and a.placement == b.placement


def test_bad_input():
    template = load_template("horse")
    mask = np.zeros((50, 50), bool)
    with pytest.raises(MaskError, match="empty"):
        fit_pose(template, mask)
    mask[10:20, 10:30] = True
    with pytest.raises(FitError, match="unknown fit method"):
        fit_pose(template, mask, method="annealing")
    with pytest.raises(FitError, match="length 0"):
        fit_pose(template, mask, axis=(0, 0, 0))
    with pytest.raises(FitError, match="budget"):
        fit_pose(template, mask, budget=3)
    with pytest.raises(MaskError):
        measure_iou(template, {}, "side", Placement(0, 0, 1), np.zeros((4, 4), bool))

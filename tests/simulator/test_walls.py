"""Wall blocks: unreachable floor with nothing on it is drawn, so what blocks MoveAhead can be seen."""

import numpy as np
from robogpt_shared.contracts.simulator import ResetRequest
from robogpt_shared.geometry import decode_depth, decode_segmentation
from robogpt_simulator.backends.builtin import BuiltinSimulator
from robogpt_shared.alfred import load_split
from robogpt_simulator.scene import GRID
from robogpt_simulator.walls import HALF, wall_blocks

# FloorPlan223 is an L-shaped living room: its missing corner has no furniture in it
TRAJ = next(t for t in sorted(load_split("valid_seen")) if "Pillow-None-FloorLamp-223" in t)


def _world():
    sim = BuiltinSimulator()
    sim.reset(options=ResetRequest(trajectory_id=TRAJ))
    return sim, sim.episode.world


def test_blocks_cover_only_unreachable_cells_and_leave_the_lattice_beside_them_clear():
    _, world = _world()
    blocks = wall_blocks(world, 2.6)
    assert blocks, "an L-shaped room has walls inside its bounding box"
    reachable = world.floor_plan.reachable | world.extra_cells
    for lo, hi in blocks:
        i_lo, i_hi = round((lo[0] + HALF) / GRID), round((hi[0] - HALF) / GRID)
        j_lo, j_hi = round((lo[2] + HALF) / GRID), round((hi[2] - HALF) / GRID)
        for i in range(i_lo, i_hi + 1):
            for j in range(j_lo, j_hi + 1):
                assert (i, j) not in reachable
    for i, j in reachable:  # no reachable lattice point within 0.2 m of a block (a 0.15 m clearance on a 5 cm map)
        x, z = i * GRID, j * GRID
        for lo, hi in blocks:
            dx = max(lo[0] - x, 0, x - hi[0])
            dz = max(lo[2] - z, 0, z - hi[2])
            assert np.hypot(dx, dz) >= 0.2 - 1e-9


def test_a_block_in_view_stops_the_rays_and_counts_as_room_in_the_segmentation():
    sim, world = _world()
    lo, hi = max(wall_blocks(world, 2.6), key=lambda b: (b[1][0] - b[0][0]) * (b[1][2] - b[0][2]))
    # stand at the reachable point nearest the largest block and face it
    centre = np.array([(lo[0] + hi[0]) / 2, (lo[2] + hi[2]) / 2])
    cells = np.array(sorted(world.floor_plan.reachable)) * GRID
    x, z = cells[np.argmin(np.hypot(*(cells - centre).T))]
    yaw = int(round(np.degrees(np.arctan2(centre[0] - x, centre[1] - z)) / 90)) * 90 % 360
    world.agent.x, world.agent.z, world.agent.rotation, world.agent.horizon = float(x), float(z), float(yaw), 0.0
    obs = sim._observe()
    depth = decode_depth(obs.frames.depth, (300, 300))
    seg = decode_segmentation(obs.frames.segmentation, (300, 300))
    centre_px = depth[140:160, 140:160]
    gap = max(lo[0] - x, x - hi[0], lo[2] - z, z - hi[2], 0)
    assert np.all(centre_px < gap + 0.5), "the block, not the room's far wall, ends the central rays"
    assert np.all(seg[140:160, 140:160] == 0)

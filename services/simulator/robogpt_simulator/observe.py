"""World -> wire: object metadata (AI2-THOR-like) and the observation with optional frames."""

from __future__ import annotations

from robogpt_shared.contracts.simulator import Frames, ObjectState, Observation
from robogpt_shared.geometry import DEFAULT_CAMERA, Camera, encode_depth, encode_rgb, encode_segmentation

from robogpt_simulator.appearance import FLAT, Appearance
from robogpt_simulator.visibility import visibility
from robogpt_simulator.world import SimObject, World


def object_state(world: World, o: SimObject, vis: dict[str, tuple[bool, float]]) -> ObjectState:
    seen, dist = vis.get(o.object_id, (False, 0.0))
    return ObjectState(
        object_id=o.object_id, object_type=o.object_type,
        position=(round(o.position[0], 4), round(o.position[1], 4), round(o.position[2], 4)),
        parent_receptacle=o.parent, receptacle_object_ids=list(o.children), visible=seen, distance=round(dist, 4),
        pickupable=o.pickupable, receptacle=o.receptacle, openable=o.openable, is_open=o.is_open,
        toggleable=o.toggleable, is_toggled=o.is_toggled, sliceable=o.sliceable, is_sliced=o.is_sliced,
        is_hot=o.object_id in world.heated, is_cold=o.object_id in world.cooled,
        is_clean=o.object_id in world.cleaned, is_dirty=o.is_dirty, is_picked_up=o.object_id == world.held,
    )


def observation(episode_id: str, step: int, world: World, *, render: bool,
                camera: Camera = DEFAULT_CAMERA, appearance: Appearance = FLAT) -> Observation:
    vis = visibility(world, camera)
    visible = [object_state(world, world.objects[oid], vis) for oid, (seen, _) in vis.items() if seen]
    frames = None
    if render:
        from robogpt_simulator.render import render_frames

        rgb, depth, seg, ids = render_frames(world, camera, appearance)
        frames = Frames(width=camera.width, height=camera.height, rgb=encode_rgb(rgb), depth=encode_depth(depth),
                        segmentation=encode_segmentation(seg), instance_ids={str(k): v for k, v in ids.items()})
    return Observation(episode_id=episode_id, step=step, pose=world.agent.pose(), held_object=world.held,
                       visible_objects=visible, frames=frames)

#!/usr/bin/env python3
"""Generates scenarios/exp*.json (run from anywhere: python3 scenarios/tools/make_scenarios.py).

World frame: z up, metres. The JSON files are the source of truth for the simulation; this
script only keeps the four experiments consistent with each other (METHOD.md section 5/6.5).
"""
import json
import math
import os

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.dirname(HERE)

CAMERA = {"fx": 800, "fy": 800, "cx": 320, "cy": 240, "width": 640, "height": 480,
          "z_min": 0.05, "max_incidence_deg": 80, "occlusion": True}


def controller(dof, **kw):
    c = {"lambda": 1.0, "p": 0.2, "alpha_px": 40, "k": 20, "p_theta": 0.1, "z_star": 1.0,
         "d_plane": 1.0, "use_eps": True, "weight_rows": True, "dof": dof,
         "select_fraction": 0.8, "satisfied_tolerance": 0.05, "min_visible_points": 4,
         "lost_ticks_to_fault": 10, "final_lambda": 1.0, "final_threshold": 1e-5,
         "final_converged_ticks": 5, "v_max": 0.5, "w_max": 0.5, "dv_max": 0.1, "dw_max": 0.1}
    c.update(kw)
    return c


BASELINE = {"lambda": 1.0, "threshold_intermediate": 1e-3, "threshold_final": 1e-5, "min_points": 4}


def r3(v):
    return [round(x, 6) for x in v]


def pose_pitch(x, y, z, pitch_deg):
    """Camera at (x, y, z) looking along +y, pitched down by pitch_deg (look_at form)."""
    p = math.radians(pitch_deg)
    return {"position": r3([x, y, z]),
            "look_at": r3([x, y + math.cos(p), z - math.sin(p)]), "up": [0, 0, 1]}


def plane(name, centre, normal, axis_u, half, rows, cols, seed, jitter=0.15, sizes=None):
    pts = {"layout": "grid", "rows": rows, "cols": cols, "fill": 0.8, "jitter": jitter, "seed": seed}
    if sizes:
        pts["feature_size_m"] = sizes
    return {"name": name, "centre": centre, "normal": normal, "axis_u": axis_u,
            "half_size": half, "points": pts}


# ---------------------------------------------------------------------------------------
# Experiments 1-2: a box-like object with a bevelled front-top edge, on a floor, in front of
# a back wall (7 planes). Box x in [-0.4, 0.4], y in [-0.3, 0.3], z in [0, 0.5].
s2 = math.sqrt(0.5)
# Feature sizes [m] (log-uniform): with camera.min_feature_px = 5 a point of size s is detected
# up to 800 * s / 5 m away, so the close-up key views hold details the far ones do not see.
FINE = [0.01, 0.05]
COARSE = [0.02, 0.08]
OBJ_ROWS = 5
OBJECT = {"planes": [
    plane("front", [0, -0.3, 0.2], [0, -1, 0], [1, 0, 0], [0.4, 0.2], OBJ_ROWS, 8, 11, sizes=FINE),
    plane("bevel", [0, -0.25, 0.45], [0, -s2, s2], [1, 0, 0], [0.4, 0.0707], 2, 8, 12, sizes=FINE),
    plane("top", [0, 0.05, 0.5], [0, 0, 1], [1, 0, 0], [0.4, 0.25], OBJ_ROWS, 8, 13, sizes=FINE),
    plane("left", [-0.4, 0, 0.25], [-1, 0, 0], [0, 1, 0], [0.3, 0.25], 3, 4, 14, sizes=FINE),
    plane("right", [0.4, 0, 0.25], [1, 0, 0], [0, 1, 0], [0.3, 0.25], 3, 4, 15, sizes=FINE),
    plane("floor", [0, -1.0, 0], [0, 0, 1], [1, 0, 0], [1.0, 0.6], 4, 6, 16, sizes=COARSE),
    plane("back_wall", [0, 1.0, 0.75], [0, -1, 0], [1, 0, 0], [1.2, 0.75], 4, 8, 17, sizes=COARSE),
]}


def object_path():
    keys = []
    # psi_0..psi_6: approach along the optical axis (level camera, y from -3.5 to -1.4)
    for k in range(7):
        keys.append(pose_pitch(0.0, -3.5 + k * 0.35, 0.3, 0.0))
    # psi_7..psi_12: rise and pitch down to see the upper part (translation along y_c, rotation about x_c)
    for k in range(1, 7):
        a = k / 6.0
        keys.append(pose_pitch(0.0, -1.4 + 0.2 * a, 0.3 + 1.1 * a, 38.0 * a))
    # psi_13..psi_19: translation along x_c to the desired area
    for k in range(1, 8):
        keys.append(pose_pitch(0.06 * k, -1.2, 1.4, 38.0))
    return keys


def look(pos, target):
    return {"position": r3(pos), "look_at": r3(target), "up": [0, 0, 1]}


# The visual memory (issue 4): the key views with one view between each pair, plus views
# that are not on the path: branches (the object from both sides, a view past the goal),
# dead ends (looking away from the object) and another part of the scene (the back wall).
OBJECT_MEMORY = {
    "start_from_memory": True, "between": 1,
    "extra_views": [
        look([1.5, -2.5, 0.5], [0, 0, 0.4]), look([-1.5, -2.5, 0.5], [0, 0, 0.4]),
        look([0.9, -1.2, 1.4], [0.9, -0.41, 0.78]), look([0, -4.5, 0.3], [0, -3.5, 0.3]),
        look([0, -3.5, 0.3], [-1, -3.5, 0.3]), look([0.0, -0.2, 1.2], [0, 1.0, 0.9]),
    ],
    "keypoints": {"seed": 7, "flipped_bits": 8, "random_fraction": 0.0, "swapped_fraction": 0.0},
    "min_edge_matches": 20, "hop_cost": 0.003, "max_replans": 5,
}


def exp1():
    keys = object_path()
    return {
        "name": "exp1_object_5dof",
        "description": "METHOD.md 5.1: 5-DOF camera around a 7-plane object, 20 key views "
                       "(approach along z, rise + pitch to see the top, then sideways along x).",
        "camera": dict(CAMERA, min_feature_px=5),
        "scene": OBJECT,
        "path": {"key_poses": keys, "max_incidence_deg": 70, "min_shared_points": 8},
        "initial_pose": keys[0],
        "robot": {"model": "free_flying"},
        "memory": OBJECT_MEMORY,
        "controller": controller("no_optical_axis_rotation"),
        "baseline": BASELINE,
        "simulation": {"dt": 0.04, "max_iterations": 4000, "noise_px": 0.0, "loss_rate": 0.0,
                       "seed": 1, "fault_stop_ticks": 25},
    }


def exp2():
    s = exp1()
    s["name"] = "exp2_object_5dof_other_start"
    s["description"] = ("METHOD.md 5.2: same image path as exp1, the robot starts 0.35 m to the "
                        "left (-x) and turned 8 deg about its y axis (towards +x): larger x "
                        "translation and y rotation at the start.")
    # yaw about camera y for a level camera = about world z; turning right (towards +x).
    yaw = math.radians(8.0)
    x0, y0, z0 = -0.35, -3.5, 0.3
    s["initial_pose"] = {"position": [x0, y0, z0],
                         "look_at": r3([x0 + math.sin(yaw), y0 + math.cos(yaw), z0]), "up": [0, 0, 1]}
    return s


# ---------------------------------------------------------------------------------------
# Experiments 3-4: a corridor along +x (floor z = 0, x in [0, 16], walls at y = +-2, end wall at x = 16).
H = 1.0  # camera height
W = 2.0  # half width of the corridor
CORRIDOR_SIZES = [0.02, 0.15]  # feature sizes [m]: detected up to 3.2 .. 24 m with 5 px


def corridor_scene():
    return {"planes": [
        plane("floor", [8.0, 0, 0], [0, 0, 1], [1, 0, 0], [8.0, W], 4, 18, 21, 0.25, CORRIDOR_SIZES),
        plane("left_wall", [8.0, W, 1.25], [0, -1, 0], [1, 0, 0], [8.0, 1.25], 4, 20, 22, 0.25, CORRIDOR_SIZES),
        plane("right_wall", [8.0, -W, 1.25], [0, 1, 0], [1, 0, 0], [8.0, 1.25], 4, 20, 23, 0.25, CORRIDOR_SIZES),
        plane("end_wall", [16.0, 0, 1.25], [-1, 0, 0], [0, 1, 0], [W, 1.25], 4, 5, 24, 0.2, [0.1, 0.3]),
    ]}


def corridor_keys():
    # (x, y, yaw_deg); psi_1, psi_3 and psi_6 are NOT aligned with the direction of travel.
    spec = [(0.0, 0.0, 0.0), (1.0, 0.1, 25.0), (2.0, 0.2, 0.0), (3.0, 0.1, -25.0), (4.0, 0.0, 0.0),
            (5.0, 0.0, 0.0), (6.0, -0.1, -20.0), (7.0, 0.0, 0.0), (8.0, 0.0, 0.0), (9.0, 0.0, 0.0)]
    return [{"position": [x, y, H], "rpy_deg": [0.0, 0.0, yaw]} for (x, y, yaw) in spec]


def yaw_view(x, y, yaw_deg):
    return {"position": [x, y, H], "rpy_deg": [0.0, 0.0, yaw_deg]}


# Corridor memory: 3 views between the key views, a side lane (views 1 m to the left and
# right of the path), a view back down the corridor, dead ends facing the walls.
CORRIDOR_MEMORY = {
    "start_from_memory": True, "between": 3,
    "extra_views": [yaw_view(2.0, 1.0, 0.0), yaw_view(4.0, 1.0, 0.0), yaw_view(6.0, -1.0, 0.0),
                    yaw_view(4.0, 0.0, 180.0), yaw_view(9.0, 0.0, 90.0), yaw_view(5.0, 0.0, -70.0)],
    "keypoints": {"seed": 9, "flipped_bits": 8, "random_fraction": 0.0, "swapped_fraction": 0.0},
    "min_edge_matches": 20, "min_edge_share": 0.5, "hop_cost": 0.001,
    "max_replans": 5,
}


def exp3():
    keys = corridor_keys()
    return {
        "name": "exp3_corridor_2dof",
        "description": "METHOD.md 5.3: camera on a plane robot (inputs v_z, w_y) in a corridor; "
                       "10 key views, psi_1/psi_3/psi_6 turned 20-25 deg from the direction of travel.",
        "camera": dict(CAMERA, max_incidence_deg=86, min_feature_px=5),
        "scene": corridor_scene(),
        "path": {"key_poses": keys, "max_incidence_deg": 82, "min_shared_points": 8},
        "initial_pose": keys[0],
        "robot": {"model": "plane"},
        "memory": CORRIDOR_MEMORY,
        # (v_z, w_y) cannot cancel a lateral offset with eq. (7): pose regulation ends the motion.
        # p_theta 0.5: with (v_z, w_y) yaw is also the only lateral visibility control; at 0.1
        # the robot backed away from M_0 and stalled (orientation against visibility).
        # d_plane 4 m: the scene's distance from the key views (it scales the pose the
        # ground-robot final servo regulates; at 1 m the pose was 4x too small and the
        # robot with the 0.3 m camera offset was lost; exp4 stalls at 0.67 mm with 5 m).
        "controller": controller("z_and_yaw", p_theta=0.5, d_plane=4.0,
                                 final_servo="ground_robot", base_offset_m=0.0,
                                 final_k_bearing=6.0, final_h_approach=8.0,
                                 final_ibvs_distance_m=0.002),
        "baseline": BASELINE,
        "simulation": {"dt": 0.04, "max_iterations": 4000, "noise_px": 0.0, "loss_rate": 0.0,
                       "seed": 1, "fault_stop_ticks": 25},
    }


def exp4():
    s = exp3()
    s["name"] = "exp4_corridor_unicycle"
    s["description"] = ("exp3's corridor and path with a differential-drive robot carrying the "
                        "camera 0.3 m ahead of its wheel axis.")
    s["robot"] = {"model": "unicycle", "camera_offset_m": 0.3, "rotation_weight_m": 1.0}
    s["controller"]["base_offset_m"] = 0.3  # the controller's model of the robot
    # Measured: with the 0.4 s transition term (the default) the unicycle's final servo slowed
    # down near the goal and then lost the set at tick ~3000 (not understood yet); without it,
    # 3005 iterations to 0.04 mm.
    s["controller"]["transition_time_s"] = 0.0
    return s


for f, s in [("exp1_object_5dof.json", exp1()), ("exp2_object_5dof_other_start.json", exp2()),
             ("exp3_corridor_2dof.json", exp3()), ("exp4_corridor_unicycle.json", exp4())]:
    with open(os.path.join(OUT, f), "w") as fh:
        json.dump(s, fh, indent=2)
        fh.write("\n")
    print("wrote", f)

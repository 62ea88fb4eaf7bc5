"""NPZ reading without numpy (Blender's Python has none), and the export rigs'
joint names in SMPL-22 order, for the Blender checks beside this file."""
import ast
import struct
import zipfile

SMPL = ["pelvis", "l_hip", "r_hip", "spine1", "l_knee", "r_knee", "spine2", "l_ankle",
        "r_ankle", "spine3", "l_foot", "r_foot", "neck", "l_collar", "r_collar", "head",
        "l_shoulder", "r_shoulder", "l_elbow", "r_elbow", "l_wrist", "r_wrist"]
MIXAMO = ["mixamorig:" + n for n in [
    "Hips", "LeftUpLeg", "RightUpLeg", "Spine", "LeftLeg", "RightLeg", "Spine1", "LeftFoot",
    "RightFoot", "Spine2", "LeftToeBase", "RightToeBase", "Neck", "LeftShoulder",
    "RightShoulder", "Head", "LeftArm", "RightArm", "LeftForeArm", "RightForeArm", "LeftHand",
    "RightHand"]]
UE5 = ["pelvis", "thigh_l", "thigh_r", "spine_01", "calf_l", "calf_r", "spine_02", "foot_l",
       "foot_r", "spine_03", "ball_l", "ball_r", "neck_01", "clavicle_l", "clavicle_r", "head",
       "upperarm_l", "upperarm_r", "lowerarm_l", "lowerarm_r", "hand_l", "hand_r"]
RIGS = {"smpl": SMPL, "mixamo": MIXAMO, "ue5": UE5}


def _load(npz_path, name, descr, code):
    with zipfile.ZipFile(npz_path) as z:
        raw = z.read(name + ".npy")
    assert raw[:6] == b"\x93NUMPY", "not an .npy"
    size_fmt = "<H" if raw[6] == 1 else "<I"
    (header_len,) = struct.unpack_from(size_fmt, raw, 8)
    offset = 8 + struct.calcsize(size_fmt)
    header = ast.literal_eval(raw[offset:offset + header_len].decode("latin1"))
    assert header["descr"] == descr and not header["fortran_order"], header
    shape = header["shape"]
    count = 1
    for n in shape:
        count *= n
    data = struct.unpack_from("<%d%s" % (count, code), raw, offset + header_len)
    return shape, data


def load_npy_f32(npz_path, name):
    """One float32 array from an .npz: its shape and its numbers, flat."""
    return _load(npz_path, name, "<f4", "f")


def load_scalar_f64(npz_path, name):
    """One float64 scalar from an .npz."""
    return _load(npz_path, name, "<f8", "d")[1][0]

"""Architecture / pipeline configurations of the SwinDePose reference.

A config is a plain dict (JSON-serialisable); it is stored verbatim in the
`vkpose.config` metadata of a .vkpw file.  `lm` and `ycb` are the official
networks (official swin_de_pose/config/common.py Config, ConfigRandLA; swin_de_pose/models/SwinDePose.py); `tiny` is a miniature with the same
topology used for the committed golden data; `small` is the trained bundled example.
Each registry entry has an `input_camera` (see below).
"""
import copy
import json

_BASE = {
    "format_version": 1,
    # input image / camera
    "img_h": 480,
    "img_w": 640,
    "in_chans": 3,
    # Swin (mmseg 0.29.1 SwinTransformer defaults, swin_de_pose/mmsegmentation/mmseg/models/backbones/swin.py SwinTransformer)
    "embed_dim": 96,
    "depths": [2, 2, 6, 2],
    "num_heads": [3, 6, 12, 24],
    "window_size": 7,
    "patch_size": 4,
    "mlp_ratio": 4,
    "qkv_bias": True,
    "ln_eps": 1e-5,
    "shift_mask_value": -100.0,
    # UPerHead (swin_de_pose/mmsegmentation/mmseg/models/decode_heads/uper_head.py, as SwinDePose.__init__ builds it)
    "uper_channels": 256,
    "uper_pool_scales": [1, 2, 3, 6],
    "uper_num_classes": 2,          # conv_seg (unused, dropped by the converter)
    # RandLA-Net (swin_de_pose/config/common.py ConfigRandLA; models/RandLA/RandLANet.py)
    "randla_in_c": 9,
    "randla_fc0_out": 8,
    "randla_d_out": [32, 64, 128, 256],
    "randla_k": 16,
    "randla_sub_ratio": [4, 4, 4, 4],
    "randla_bn_eps": 1e-6,
    "randla_leaky_slope": 0.2,
    # heads (swin_de_pose/models/SwinDePose.py SwinDePose.__init__)
    "head_hidden": 128,
    "head_bn_eps": 1e-5,
    # sizes
    "n_points": 19200,
    "n_kps": 8,
    "n_classes": 2,
    # pre/post-processing (linemod_dataset.py Dataset.get_item; utils/pvn3d_eval_utils_kpls.py cal_frame_poses)
    "dataset": "linemod",           # linemod | ycb  (depth units / xyz rules: the linemod and ycb Dataset.get_item)
    "depth_to_m": 0.001,
    "fill_max_depth": 3.0,
    "normal_kernel": 5,
    "normal_dist_thr": 2000,
    "normal_diff_thr": 20,
    "min_valid_points": 400,
    "meanshift_bw": 0.04,
    "meanshift_max_iter": 300,
    "image_modality": "normal_angles",  # normal_angles | rgb (what the image branch sees)
}


def _mk(name, **kw):
    c = copy.deepcopy(_BASE)
    c.update(kw)
    c["name"] = name
    return c


CONFIGS = {
    "lm": _mk("lm"),
    "ycb": _mk("ycb", n_classes=22, dataset="ycb", depth_to_m=0.0001),
    # Miniature network: 120x160 input gives Swin grids 30x40, 15x20, 8x10, 4x5:
    # every stage needs window padding (none is a multiple of 7) and the
    # 15x20 -> 8x10 PatchMerging needs corner padding (odd height).
    "tiny": _mk(
        "tiny",
        img_h=120, img_w=160,
        embed_dim=8, depths=[2, 2, 2, 2], num_heads=[1, 2, 4, 8],
        uper_channels=16,
        randla_d_out=[8, 16, 16, 32],
        head_hidden=16,
        n_points=1024,
    ),
}
# The tiny network on the colour image (image_modality rgb, as the released YCB-Video loader
# feeds it): the parity set of the engine's colour path.
CONFIGS["tiny_rgb"] = _mk("tiny_rgb", **{k: v for k, v in CONFIGS["tiny"].items() if k != "name"})
CONFIGS["tiny_rgb"]["image_modality"] = "rgb"
# The trained bundled example (weights_converter/README.md, "Training"): a 160x120 window of the
# LineMod camera, a narrow Swin (embed 16), UPerHead 32, RandLA 8-64, heads 32, 1024 points.
CONFIGS["small"] = _mk("small", img_h=120, img_w=160, embed_dim=16, depths=[2, 2, 2, 2], num_heads=[1, 2, 4, 8],
                       uper_channels=32, randla_d_out=[8, 16, 32, 64], head_hidden=32, n_points=1024)

# The camera each configuration is trained for ("input_camera", checked by convert.py and read by
# vkpose): the pinhole intrinsics in pixels of the frames the training images come from, their
# size, and whether the network's img_w x img_h input is a window cut anywhere out of such a frame
# (window true: cx, cy are the whole frame's) or the whole frame (window false: the frame size is
# the input size).
LINEMOD_K = (572.4114, 573.57043, 325.2611, 242.04899)     # the LineMod / LM-O Kinect, 640x480
YCB_K1 = (1066.778, 1067.487, 312.9869, 241.3109)          # YCB-Video camera 1 (videos 0000-0059 and data_syn), 640x480


def _camera(k, width, height, window):
    fx, fy, cx, cy = k
    return {"fx": fx, "fy": fy, "cx": cx, "cy": cy, "frame_width": width, "frame_height": height,
            "window": window}


CONFIGS["lm"]["input_camera"] = _camera(LINEMOD_K, 640, 480, False)
CONFIGS["ycb"]["input_camera"] = _camera(YCB_K1, 640, 480, False)
# small: trained on 160x120 windows anywhere in the 640x480 LineMod frame (synth.py).
CONFIGS["small"]["input_camera"] = _camera(LINEMOD_K, 640, 480, True)
# tiny / tiny_rgb are miniature parity networks, not trained for a camera: nominally a whole 160x120
# frame with the LineMod focal length and the centre pixel as principal point (the golden frames
# of make_golden.py move the principal point to centre the target).
for _n in ("tiny", "tiny_rgb"):
    CONFIGS[_n]["input_camera"] = _camera(LINEMOD_K[:2] + (79.5, 59.5), 160, 120, False)


def get_config(name_or_dict, **overrides):
    if isinstance(name_or_dict, dict):
        c = copy.deepcopy(name_or_dict)
    else:
        if name_or_dict not in CONFIGS:
            raise KeyError("unknown config %r (known: %s)" % (name_or_dict, ", ".join(sorted(CONFIGS))))
        c = copy.deepcopy(CONFIGS[name_or_dict])
    c.update(overrides)
    return c


def stage_dims(cfg):
    return [cfg["embed_dim"] * 2 ** i for i in range(len(cfg["depths"]))]


def decoder_dims(cfg):
    """(d_in, d_out) of the 4 RandLA decoder convs (official Network.__init__)."""
    d = cfg["randla_d_out"]
    n = len(d)
    out = []
    cur = 2 * d[-1]
    for j in range(n):
        if j < n - 1:
            din, dout = cur + 2 * d[-j - 2], 2 * d[-j - 2]
        else:
            din, dout = 4 * d[-n], 2 * d[-n]
        out.append((din, dout))
        cur = dout
    return out


def point_feat_dim(cfg):
    return decoder_dims(cfg)[-1][1]


def level_sizes(cfg):
    n = [cfg["n_points"]]
    for r in cfg["randla_sub_ratio"]:
        n.append(n[-1] // r)
    return n


def to_json(cfg):
    return json.dumps(cfg, sort_keys=True)

#!/usr/bin/python3
"""Writes the seed corpora of the fuzz targets into tests/fuzz/corpus/<target>/ and the dictionaries.

Every seed is made here from the project itself: the CLI's own output (`isc3 config --defaults`,
`isc3 data generate`), the Panda URDF and a policy file from assets/, and small hand-written edge
cases. Nothing is fetched. Usage: tests/fuzz/make_corpus.py path/to/isc3  (rerun: same files)
"""
import os
import struct
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
CORPUS = os.path.join(HERE, "corpus")


def put(target, name, data):
    d = os.path.join(CORPUS, target)
    os.makedirs(d, exist_ok=True)
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)


def fnv1a64(b):
    h = 0xcbf29ce484222325
    for c in b:
        h ^= c
        h = (h * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
    return h


def tensor_file(description, tensors):
    """An isc3 tensor file image (core/nn/tensor_file.hpp); tensors: (name, elem, rows, cols, data)."""
    body = b""
    for name, elem, rows, cols, data in tensors:
        body += struct.pack("<I", len(name)) + name.encode() + struct.pack("<BII", elem, rows, cols) + data
    desc = description.encode()
    total = 32 + len(desc) + len(body) + 8
    head = b"ISC3TNSR" + struct.pack("<IIQII", 1, 0, total, len(tensors), len(desc))
    img = head + desc + body
    return img + struct.pack("<Q", fnv1a64(img))


def floats(n, v=0.5):
    return struct.pack("<%df" % n, *([v] * n))


def doubles(vals):
    return struct.pack("<%dd" % len(vals), *vals)


def main():
    isc3 = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "build", "bin", "isc3")

    # ---- trajectory CSV
    with tempfile.TemporaryDirectory() as tmp:
        for kind in ("shapes", "text"):
            out = os.path.join(tmp, kind)
            subprocess.run([isc3, "data", "generate", "--out", out, "--samples", "600", "--kind", kind,
                            "--seed", "2", "--test-fraction", "0"], check=True, stdout=subprocess.DEVNULL)
            with open(os.path.join(out, "train", "traj_0000.csv")) as f:
                put("trajectory_csv", "generated_%s.csv" % kind, "".join(f.readlines()[:40]))
    put("trajectory_csv", "extra_columns.csv", "t,x,y,z,force\n0,1,2,3,9\n0.5,1.5,2,3,9\n1,2,2,3,9\n")
    put("trajectory_csv", "crlf.csv", "t,x,y,z\r\n0,0,0,0\r\n0.008333,0.1,0,0\r\n0.016667,0.2,0,0\r\n")
    put("trajectory_csv", "exponents.csv", "t,x,y,z\n0,1e1,-2E-3,+3\n1e-3,.5,5.,-0\n")
    put("trajectory_csv", "header_only.csv", "t,x,y,z\n")
    put("trajectory_csv", "long_span.csv", "t,x,y,z\n0,0,0,0\n100,1,1,1\n")

    # ---- TOML config
    defaults = subprocess.run([isc3, "config", "--defaults"], check=True, capture_output=True, text=True).stdout
    put("config_toml", "defaults.toml", defaults)
    put("config_toml", "small.toml", "seed = 7\n[time]\nsubsteps = 3\n[episode]\nlength_slots = 50\nwarmup_slots = 5\n")
    put("config_toml", "channel.toml",
        '[channel]\nloss_model = "gilbert_elliott"\nloss_p = 0.1\ndelay_slots = 2\ndisturbance = true\n')
    put("config_toml", "inline.toml", 'env = { psnr_mode = "fixed", every_s = 1 }\nspaces.touch_lo_mm = [-1.0, -2.0, -3.0]\n')
    put("config_toml", "empty.toml", "")
    keys, sections, choices = [], set(), set()
    section = ""
    for line in defaults.splitlines():
        if line.startswith("#") and "; one of " in line:  # a choice field's values, from its comment
            choices.update(line.split("; one of ", 1)[1].split())
        elif line.startswith("["):
            section = line.strip("[]")
            sections.add(section)
        elif "=" in line and not line.startswith("#"):
            keys.append(line.split("=")[0].strip())
    with open(os.path.join(HERE, "config.dict"), "w") as f:
        f.write("# libFuzzer dictionary of the config: sections and keys (tests/fuzz/make_corpus.py)\n")
        for s in sorted(sections):
            f.write('"[%s]"\n' % s)
        for k in sorted(set(keys)):
            f.write('"%s"\n' % k)
        for tok in ("true", "false", "nan", "inf", "-inf", "1e308"):
            f.write('"%s"\n' % tok)
        for c in sorted(choices | {"synthetic", "fixed", "d3qn"}):  # string values, quoted
            f.write('"\\x22%s\\x22"\n' % c)

    # ---- model files: flags byte (bit 0 fix size, bit 1 fix checksum) + image
    put("model_file", "tiny.bin", b"\x03" + tensor_file("tiny", [("w", 4, 2, 2, floats(4)), ("b", 8, 1, 1, doubles([1.0]))]))
    put("model_file", "tiny_raw.bin", b"\x00" + tensor_file("tiny", [("w", 4, 2, 2, floats(4))]))
    put("model_file", "policy_update_small.bin",
        b"\x03" + tensor_file("isc3-policy update d3qn small", [("net.l0.w", 4, 3, 2, floats(6)),
                                                                ("obs_scale", 8, 2, 1, doubles([1.0, 20.0]))]))
    put("model_file", "policy_gain_small.bin",
        b"\x03" + tensor_file("isc3-policy gain td3 small", [("obs_scale", 8, 2, 1, doubles([1.0, 20.0]))]))
    put("model_file", "sfe_small.bin",
        b"\x03" + tensor_file("isc3 sfe mine small", [("meta", 8, 4, 1, doubles([3, 1.0, 0.0, 120]))]))
    put("model_file", "sfr_small.bin", b"\x03" + tensor_file("isc3 sfr lstm small", [("meta", 8, 4, 1, doubles([1, 2, 3, 4]))]))
    with open(os.path.join(ROOT, "assets", "models", "case5_update.isc3nn"), "rb") as f:
        put("model_file", "case5_update.bin", b"\x00" + f.read())
    # Regression (fixed in core/nn/tensor_file.cpp): rows * cols * 8 wraps around 2^64 to 64 bytes, so
    # the old bounds check accepted a 1073807362 x 2147352580 tensor stored in 64 bytes.
    put("model_file", "regression_shape_overflow.bin",
        b"\x03" + tensor_file("overflow", [("big", 8, 1073807362, 2147352580, doubles([0.0] * 8))]))

    # ---- URDF
    with open(os.path.join(ROOT, "assets", "panda", "panda.urdf")) as f:
        put("urdf", "panda.urdf", f.read())
    link = ('<link name="%s"><inertial><mass value="1"/><origin xyz="0 0 0.1"/>'
            '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>'
            '<visual><geometry>%s</geometry></visual><collision><geometry>%s</geometry></collision></link>')
    put("urdf", "one_link.urdf", '<robot name="r">' + link % ("base", '<box size="1 1 1"/>', '<sphere radius="0.5"/>') + "</robot>")
    put("urdf", "chain.urdf",
        '<robot name="r">' + link % ("a", '<cylinder radius="0.1" length="0.5"/>', '<box size="0.1 0.1 0.1"/>')
        + link % ("b", '<sphere radius="0.2"/>', '<sphere radius="0.2"/>')
        + link % ("c", '<mesh filename="package://panda/meshes/collision/link1.stl" scale="1 1 1"/>', '<box size="1 1 1"/>')
        + '<joint name="j1" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0 0 0.5" rpy="0 0 1.57"/>'
          '<axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="2" effort="10"/></joint>'
        + '<joint name="j2" type="prismatic"><parent link="b"/><child link="c"/><axis xyz="1 0 0"/>'
          '<limit lower="0" upper="0.2" velocity="1" effort="5"/></joint></robot>')
    with open(os.path.join(HERE, "urdf.dict"), "w") as f:
        f.write("# libFuzzer dictionary of URDF (tests/fuzz/make_corpus.py)\n")
        for tok in ("<robot", "</robot>", "<link", "</link>", "<joint", "</joint>", "name=", "type=", "<parent link=",
                    "<child link=", "<origin", "xyz=", "rpy=", "<axis", "<limit", "lower=", "upper=", "velocity=",
                    "effort=", "<inertial>", "<mass value=", "<inertia", "ixx=", "<visual>", "<collision>",
                    "<geometry>", "<box size=", "<cylinder", "radius=", "length=", "<sphere", "<mesh filename=",
                    "scale=", "\\x22revolute\\x22", "\\x22continuous\\x22", "\\x22prismatic\\x22", "\\x22fixed\\x22",
                    "\\x22floating\\x22", "\\x22planar\\x22", "package://", "nan", "inf", "1e308", "/>"):
            f.write('"%s"\n' % tok.replace('"', "\\x22"))

    # ---- C ABI: TOML, NUL, then calls (opcode byte + operands, see fuzz_capi.cpp)
    def step(a, k):
        return bytes([1, a & 0xFF]) + struct.pack("<f", k)

    def prog(*calls):
        return b"".join(calls)
    small = "[episode]\nlength_slots = 40\nwarmup_slots = 4\n[time]\nsubsteps = 2\n"
    put("capi", "normal.bin", small.encode() + b"\0" + prog(bytes([0, 1]), *[step(i % 2, 0.25) for i in range(60)]))
    put("capi", "bad_actions.bin", small.encode() + b"\0" + prog(
        bytes([0, 2]), step(0, float("nan")), step(5, 0.0), step(-1, float("inf")), step(1, -1e30), step(1, 3.0),
        bytes([2, 1]), bytes([2, 1]), bytes([3]) + struct.pack("<f", float("-inf")), bytes([3]) + struct.pack("<f", 0.5),
        bytes([4, 0]), bytes([4, 1]), bytes([4, 7]), bytes([5])))
    put("capi", "before_reset.bin", small.encode() + b"\0" + prog(step(1, 0.0), bytes([3, 0, 0, 0, 0]), bytes([5]), bytes([0, 9])))
    put("capi", "fixed_psnr.bin", ('[env]\npsnr_mode = "fixed"\n[channel]\npsnr_db = -20.0\nloss_model = "bernoulli"\n'
                                   'loss_p = 0.5\ndisturbance = true\n' + small).encode() + b"\0"
        + prog(bytes([0, 3]), *[step(0, 1.0) for i in range(50)]))
    put("capi", "bad_config.bin", b"[time]\nsubsteps = 0\n\0" + bytes([0, 1]))
    print("corpora written to", CORPUS)


if __name__ == "__main__":
    main()

"""ParaView view of a lamina run, written into the run's folder as view.py.

    paraview --script=view.py                       # the GUI, pipeline set up
    pvpython view.py                                # a window of its own
    pvpython view.py --screenshot out.png --hide-intact --view back

It opens particles.pvd, mirrors the modelled part into the whole plate
(across the case's symmetry planes), colours each particle by its most
severe damage mode with the colours and legend of the PNG maps (maps/), and
sets the camera to one of the paper's views. docs/outputs.md, "view.py",
lists the options. Without a display (no DISPLAY on Linux) and with
--screenshot it starts a virtual one (Xvfb) where that is installed, since
Debian's ParaView renders through X.
"""

import argparse
import builtins
import json
import os
import shutil
import sys

# Written by lamina from the run's resolved case: the symmetry planes, the
# spacing, the plate and the damage modes with their colours.
SETTINGS = json.loads(r"""@LAMINA_VIEW_SETTINGS@""")

VIEWS = ("front", "back", "p_section", "n_section", "oblique")


def parse_arguments(argv):
    parser = argparse.ArgumentParser(
        prog="view.py",
        description="ParaView view of the lamina run " + SETTINGS["case"] + ".")
    parser.add_argument("--screenshot", metavar="PNG",
                        help="save the view as this PNG and exit")
    parser.add_argument("--size", default="1600x1000", metavar="WxH",
                        help="screenshot size in pixels (default 1600x1000)")
    parser.add_argument("--view", default="front",
                        choices=VIEWS + ("section",),
                        help="front and back faces (Fig. 5), the P- and N-section "
                        "(y = 0 and x = 0, Fig. 6; section: the P-section), or oblique")
    parser.add_argument("--hide-intact", action="store_true",
                        help="hide the particles that no damage mode has reached")
    parser.add_argument("--time", type=float, metavar="US",
                        help="the frame nearest this time in us from the start "
                        "(default: the last)")
    parser.add_argument("--initial", action="store_true",
                        help="draw the particles at their initial positions, as the "
                        "PNG maps are")
    parser.add_argument("--no-projectile", action="store_true", help="hide the ball")
    parser.add_argument("--folder", help="the run's folder (default: this script's)")
    # The GUI passes no arguments of ours; ignore what is not ours.
    args, _ = parser.parse_known_args(argv)
    if args.view == "section":
        args.view = "p_section"
    try:
        width, height = (int(v) for v in args.size.lower().split("x"))
    except ValueError:
        parser.error("--size: expected WIDTHxHEIGHT, e.g. 1600x1000")
    args.resolution = [width, height]
    return args


def run_folder(args):
    candidates = []
    if args.folder:
        candidates.append(args.folder)
    if "__file__" in globals():
        candidates.append(os.path.dirname(os.path.abspath(__file__)))
    candidates += [SETTINGS["folder"], os.getcwd()]
    for folder in candidates:
        if os.path.isfile(os.path.join(folder, SETTINGS["pvd"])):
            return folder
    sys.exit("view.py: no %s in %s" % (SETTINGS["pvd"], ", ".join(candidates)))


def launched_as_script():
    """Whether pvpython runs this file (sys.argv[0] is this file), not the
    GUI (whose argv names paraview, and whose views need no Interact)."""
    argv = getattr(sys, "argv", [""])
    return ("__file__" in globals() and bool(argv) and
            os.path.basename(argv[0]) == os.path.basename(__file__))


def start_virtual_display(resolution):
    """Without a display, start a virtual one (Xvfb) for this process, since
    Debian's ParaView has no offscreen context of its own; it ends with the
    script. Does nothing where a display exists or Xvfb is not installed.
    Returns the function that stops it (pvpython may exit without running
    atexit's functions), or None."""
    if not sys.platform.startswith("linux") or os.environ.get("DISPLAY"):
        return None
    xvfb = shutil.which("Xvfb")
    if not xvfb:
        return None
    import atexit
    import subprocess
    width, height = resolution
    # A 24-bit screen (at depth 8 there is no GLX visual); -displayfd picks a
    # free display and writes its number once the server is ready; -noreset
    # keeps it from resetting when ParaView closes its probe's connection
    # (the next connection, made during the reset, would fail).
    read_end, write_end = os.pipe()

    def end_with_parent():
        # The server goes when this process does, even when it is killed.
        import ctypes
        import signal
        ctypes.CDLL(None).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG

    server = subprocess.Popen(
        [xvfb, "-displayfd", str(write_end), "-nolisten", "tcp", "-noreset", "-screen", "0",
         "%dx%dx24" % (builtins.max(width, 1280), builtins.max(height, 1024))],
        pass_fds=(write_end,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        preexec_fn=end_with_parent)
    os.close(write_end)
    with os.fdopen(read_end) as f:
        number = f.readline().strip()
    if not number:
        server.kill()
        return None

    def stop():
        # Wait until it has gone: a server still shutting down removes the
        # socket of the next one that took its display number.
        server.terminate()
        try:
            server.wait(timeout=10)
        except subprocess.TimeoutExpired:
            server.kill()

    atexit.register(stop)
    os.environ["DISPLAY"] = ":" + number
    return stop


# The most severe mode of each particle, as the PNG maps rank them, as one
# number: 0 intact, 1.. the modes from the least severe up, then the ball.
MODE_SCRIPT = r"""
import numpy
modes = %s
projectile_rank = %d
data = inputs[0]
flags = numpy.asarray(data.PointData["damage"]).astype(numpy.int64)
body = numpy.asarray(data.PointData["body"]).astype(numpy.int64)
rank = numpy.zeros(flags.shape[0], dtype=numpy.int32)
for value, flag in modes:  # least severe first: the most severe is set last
    rank[(flags & flag) != 0] = value
rank[body == 0] = projectile_rank
output.ShallowCopy(data.VTKObject)
output.PointData.append(rank, "damage_rank")
"""


def category_table(pv):
    lut = pv.GetColorTransferFunction("damage_rank")
    lut.InterpretValuesAsCategories = 1
    annotations, colours = [], []
    for category in SETTINGS["categories"]:
        annotations += [str(category["rank"]), category["label"]]
        colours += [c / 255.0 for c in category["colour"]]
    lut.Annotations = annotations
    lut.IndexedColors = colours
    return lut


def threshold(pv, source, low, high):
    t = pv.Threshold(Input=source)
    t.Scalars = ["POINTS", "damage_rank"]
    try:  # ParaView 5.10 and later
        t.LowerThreshold, t.UpperThreshold = low, high
        t.ThresholdMethod = "Between"
    except AttributeError:
        t.ThresholdRange = [low, high]
    return t


def reflect(pv, source, axis, offset, copy_input):
    r = pv.Reflect(Input=source)
    r.Plane = "XYZ"[axis]
    r.Center = offset
    r.CopyInput = 1 if copy_input else 0
    return r


def clip_half(pv, source, axis, keep_positive):
    c = pv.Clip(Input=source)
    c.ClipType = "Plane"
    c.ClipType.Origin = [0.0, 0.0, 0.0]
    normal = [0.0, 0.0, 0.0]
    # Clip keeps the side behind the normal (Invert, its default).
    normal[axis] = -1.0 if keep_positive else 1.0
    c.ClipType.Normal = normal
    c.Crinkleclip = 1  # whole particles, none cut
    return c


def whole_plate(pv, source, view):
    """The modelled part mirrored across the symmetry planes; for a section,
    the half of the whole plate behind the section plane only."""
    # The section plane's axis and the half kept: the P-section (y = 0) keeps
    # y > 0 and is seen from -y; the N-section (x = 0) keeps x < 0 and is seen
    # from +x, so that both show the plate's width running to the right.
    section = {"p_section": (1, True), "n_section": (0, False)}.get(view)
    out = source
    mirrored = set()
    for plane in SETTINGS["mirror_planes"]:
        axis, offset = plane["axis"], plane["offset"]
        mirrored.add(axis)
        if section and axis == section[0]:
            if not section[1]:
                out = reflect(pv, out, axis, offset, copy_input=False)
            continue
        out = reflect(pv, out, axis, offset, copy_input=True)
    if section and section[0] not in mirrored:
        out = clip_half(pv, out, section[0], section[1])
    return out


def set_camera(pv, view, name):
    # builtins': ParaView's Python may have put numpy's max and min in scope.
    sx, sy, sz = SETTINGS["plate_size_m"]
    distance = 4.0 * builtins.max(sx, sy)
    middle = [0.0, 0.0, -0.5 * sz]
    # position offset from the middle, view-up, half the height shown
    cameras = {
        "front": ([0, 0, distance], [0, 1, 0], 0.55 * sy),
        "back": ([0, 0, -distance], [0, 1, 0], 0.55 * sy),
        "p_section": ([0, -distance, 0], [0, 0, 1], 0.3 * sx),
        "n_section": ([distance, 0, 0], [0, 0, 1], 0.3 * sy),
        "oblique": ([0.55 * distance, -0.8 * distance, 0.6 * distance], [0, 0, 1], 0.5 * sx),
    }
    offset, up, scale = cameras[name]
    view.CameraFocalPoint = middle
    view.CameraPosition = [m + o for m, o in zip(middle, offset)]
    view.CameraViewUp = up
    view.CameraParallelProjection = 0 if name == "oblique" else 1
    view.CameraParallelScale = scale
    if name == "oblique":
        view.CameraViewAngle = 30.0
        pv.ResetCamera(view)


def main(argv):
    args = parse_arguments(argv)
    stop_display = start_virtual_display(args.resolution) if args.screenshot else None
    try:
        show(args)
    finally:
        if stop_display:
            stop_display()


def show(args):
    import paraview
    from paraview import simple as pv

    folder = run_folder(args)
    reader = pv.PVDReader(FileName=os.path.join(folder, SETTINGS["pvd"]))
    times = list(reader.TimestepValues) if reader.TimestepValues else [0.0]
    time = times[-1]
    if args.time is not None:
        time = builtins.min(times, key=lambda t: builtins.abs(t - args.time * 1e-6))

    ranked = pv.ProgrammableFilter(Input=reader)
    ranked.OutputDataSetType = "Same as Input"
    ranked.Script = MODE_SCRIPT % (
        repr(sorted((c["rank"], c["flag"]) for c in SETTINGS["categories"] if c["flag"])),
        SETTINGS["projectile_rank"])
    source = ranked
    if args.initial:
        source = pv.WarpByVector(Input=source)
        source.Vectors = ["POINTS", "displacement"]
        source.ScaleFactor = -1.0
    if args.hide_intact or args.no_projectile:
        top = SETTINGS["projectile_rank"] - (1 if args.no_projectile else 0)
        source = threshold(pv, source, 0.5 if args.hide_intact else -0.5, top + 0.5)
    shown = whole_plate(pv, source, args.view)

    view = pv.GetActiveViewOrCreate("RenderView")
    view.ViewSize = args.resolution
    view.ViewTime = time
    try:
        view.UseColorPaletteForBackground = 0
    except AttributeError:
        pass
    view.Background = [1.0, 1.0, 1.0]
    view.OrientationAxesVisibility = 1

    display = pv.Show(shown, view)
    display.Representation = "Point Gaussian"
    display.GaussianRadius = 0.5 * SETTINGS["spacing_m"]
    display.ShaderPreset = "Sphere"
    pv.ColorBy(display, ("POINTS", "damage_rank"))
    display.LookupTable = category_table(pv)
    display.SetScalarBarVisibility(view, True)
    bar = pv.GetScalarBar(display.LookupTable, view)
    bar.Title = "most severe damage"
    bar.ComponentTitle = ""
    bar.TitleColor = [0.0, 0.0, 0.0]
    bar.LabelColor = [0.0, 0.0, 0.0]

    title = pv.Text(Text="%s: %g m/s, t = %.3g us (%.3g us after contact), %s" % (
        SETTINGS["case"], SETTINGS["velocity_m_s"], time * 1e6,
        (time - SETTINGS["contact_time_s"]) * 1e6, args.view.replace("_", "-")))
    text = pv.Show(title, view)
    text.Color = [0.0, 0.0, 0.0]
    text.FontSize = 14
    try:
        text.WindowLocation = "Upper Center"
    except ValueError:
        pass

    set_camera(pv, view, args.view)
    pv.Render(view)
    if args.screenshot:
        pv.SaveScreenshot(args.screenshot, view, ImageResolution=args.resolution,
                          TransparentBackground=0)
        print("view.py: %s (%s, t = %.3g us)" % (args.screenshot, args.view, time * 1e6))
    elif not paraview.fromGUI and launched_as_script():
        pv.Interact(view)  # pvpython: a window until it is closed


# Run on loading in every host: pvpython, the GUI's --script (whose module
# name is not always __main__) and its Python shell.
main(getattr(sys, "argv", [""])[1:])

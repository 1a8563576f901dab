"""The PNG figures of the command line, drawn without matplotlib: Python lays each figure out (panels,
ticks, labels, the 3D view of the arm) and the compiled canvas of the core (``armlab._core.Canvas``)
rasterises it, anti-aliased, in a few tens of milliseconds. ``armlab simulate --plot``, ``armlab
scenario --plot`` and ``armlab demo`` write their PNG files this way; the functions of
:mod:`armlab.viz.time` draw the same figures with matplotlib (for notebooks, SVG and PDF, and for
changing them), and :mod:`armlab.viz.raster` reads the same palette and shading
(:mod:`armlab.viz.look`).

The modules: :mod:`~armlab.viz.raster.canvas` (the canvas, its font and units),
:mod:`~armlab.viz.raster.panels` (2D panels: limits, ticks, frames, legends),
:mod:`~armlab.viz.raster.time` (the joint responses and the trajectory grid) and
:mod:`~armlab.viz.raster.tool_path` (the tool path over the arm in 3D).
"""

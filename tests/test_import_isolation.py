"""The maths core must not pull in OpenCascade, build123d or CadQuery."""

import subprocess
import sys


def test_import_rbcad_loads_no_cad_library():
    """The maths layer (and the command's module) import neither OCP nor build123d/CadQuery, nor the
    optional plotting, meshing or optimisation libraries; those load only when used."""
    code = (
        "import sys, rbcad, rbcad.bezier, rbcad.bspline, rbcad.bernstein, rbcad.selfcheck, rbcad.cli\n"
        "import rbcad.circles, rbcad.analysis, rbcad.theory, rbcad.composition, rbcad.surface, rbcad.recognize\n"
        "import rbcad.steptext, rbcad.registry, rbcad.plot, rbcad.jobs\n"
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in {'OCP', 'build123d', 'cadquery', 'matplotlib', 'trimesh', 'scipy'})\n"
        "print(','.join(bad))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "", f"import rbcad loaded: {out.stdout.strip()}"


def test_public_names():
    import rbcad

    for name in ["RationalBezier", "RationalBSpline", "bernstein_product", "RbcadError", "__version__"]:
        assert hasattr(rbcad, name)
    assert issubclass(rbcad.RbcadError, ValueError)

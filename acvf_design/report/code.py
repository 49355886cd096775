"""The Generated-code section: the derivation in LaTeX (source, and rendered by matplotlib mathtext where it can) and the C.

The derivation is :func:`acvf_design.laws.derive.derive` of the proposed law on the Table I path (or the
user's path); the files are :func:`acvf_design.laws.generate.generate_code` (what ``acvf derive --out`` writes), written under ``code/`` in the
report. The page must be readable offline, so no MathJax: each term's LaTeX source is shown in a
``<pre>`` block, with an SVG rendered by mathtext beside it where mathtext parses the expression.
"""

from __future__ import annotations

import io
import warnings

import sympy as sp

from acvf_design.fileio import atomic_write_text
from acvf_design.laws.derive import derive
from acvf_design.laws.generate import generate_code
from acvf_design.paths import parse_path
from acvf_design.report.config import Context
from acvf_design.report.section import Block, Section
from acvf_design.sim.scenarios import load_scenario

#: Longest LaTeX source rendered as an image (longer ones would not fit the page width).
MAX_RENDERED_CHARS = 220


def _render_latex(source: str, fontsize: int = 17) -> bytes | None:
    """``source`` rendered as an SVG by matplotlib mathtext, or None where mathtext cannot parse it."""
    from acvf_design.sim.plotting import pyplot

    plt = pyplot()
    fig = plt.figure(figsize=(0.01, 0.01))
    try:
        fig.text(0, 0, f"${source}$", fontsize=fontsize)
        buffer = io.BytesIO()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            fig.savefig(buffer, format="svg", bbox_inches="tight", pad_inches=0.02, transparent=True)
        return buffer.getvalue()
    except (ValueError, RuntimeError):
        return None
    finally:
        plt.close(fig)


def build(ctx: Context, sec: Section) -> None:
    """Fill the section (see the module docstring).

    Parameters
    ----------
    ctx
        The report build (its options, study sizes and the runs other sections flew).
    sec
        The section to fill.

    Examples
    --------
    >>> from acvf_design.report.build import SECTIONS
    >>> [key for key, _title, builder in SECTIONS if builder is build]
    ['generated_code']
    """
    import matplotlib

    spec = ctx.options.user.spec() if ctx.options.user is not None else parse_path(load_scenario("table1").path)
    ctx.step("generated code: derive")
    derivation = derive(spec, "proposed")
    files = generate_code(derivation)  # the files `acvf derive --out` writes for the same path
    written = []
    for name, text in sorted(files.items()):
        atomic_write_text(ctx.folder / "code" / name, text)
        written.append(f"code/{name}")
    sec.files.extend(written)
    sec.put(["path"], derivation.spec.text)
    sec.put(["path_description"], derivation.spec.describe())
    sec.put(["law"], derivation.law.name)
    sec.put(["parameters"], {p.name: p.default for p in derivation.law.params})
    sec.put(["files"], written)
    sec.p(
        f"The proposed law derived with SymPy on {derivation.spec.describe()}. Every term's LaTeX source is shown (the page "
        "needs no network); where matplotlib's mathtext can draw it, the rendering is shown above the source. The generated "
        "files (as `acvf derive --path PATH --out DIR` writes them):"
    )
    labels = {
        "code/derivation.md": "every term in LaTeX, with the program steps",
        "code/guidance.c": "C99 guidance function, no allocation",
        "code/guidance.h": "its header (acvf_params, acvf_terms)",
        "code/guidance.py": "NumPy/scalar Python, importable without sympy or casadi",
    }
    sec.links([(name, labels.get(name, "generated file")) for name in written])
    terms = []
    rendered = 0
    with matplotlib.rc_context({"svg.fonttype": "path"}):
        for i, term in enumerate(derivation.terms):
            source = f"{term.latex_name} = {sp.latex(term.expr)}"
            image = _render_latex(source) if len(source) <= MAX_RENDERED_CHARS else None
            src = sec.image(image, f"term_{i:02d}_{term.key}", "svg", term.label) if image else None
            rendered += image is not None
            terms.append({"key": term.key, "label": term.label, "equation": term.equation, "latex": source, "image": src})
    sec.put(["terms"], terms)
    sec.put(["rendered_terms"], rendered)
    sec.h3("Derivation")
    sec.blocks.append(Block("terms", terms))
    sec.details("derivation.md (the whole derivation, with the program steps, as written by acvf derive)")
    sec.code(files["derivation.md"], title="derivation.md", language="markdown")
    sec.end()
    sec.h3("Generated C (C99, no allocation)")
    sec.code(files["guidance.h"], title="guidance.h", language="c")
    sec.code(files["guidance.c"], title="guidance.c", language="c")


__all__ = ["MAX_RENDERED_CHARS", "build"]

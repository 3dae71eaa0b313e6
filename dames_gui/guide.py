"""Help > Modeling guide: the thesis's twelve modeling steps (chapter II, 2.2) and
where each goes in DAMES.  A link opens the editor page that holds that step."""
from __future__ import annotations

from html import escape

from PySide6.QtCore import Signal
from PySide6.QtWidgets import QDialog, QTextBrowser, QVBoxLayout

#: (step, title, what it produces, DAMES page key) - page keys as in records.KINDS,
#: or 'code:<section>' for the expression editor
STEPS = (
    (1, "Identify the mechanism coordinates",
     "the varying coordinates phi1..phiM (nco); primary ones numbered last", "char"),
    (2, "Identify the elements", "one element record per element (cl, ivl, alc, ialv)",
     "elements"),
    (3, "Identify the closed loops", "loops traced clockwise; open chains closed by "
     "virtual elements (ar = ami = 0)", "loops"),
    (4, "Identify the joints", "joint records: the element path from the origin", "joints"),
    (5, "Identify the elastic freedoms", "N1..N6 of each element: active 1..Np first, "
     "then primary, then restrained", "elements"),
    (6, "Identify the elastic properties", "ar, ami of each element and el", "elements"),
    (7, "Identify the inertial properties", "xma, xmoi lumped at the joints", "joints"),
    (8, "Model the moving slider path", "variable-mass records and length constraints",
     "variable_masses"),
    (9, "Model the time-dependent motion generators", "tc, ptc, pttc ... in #uscons",
     "code:uscons"),
    (10, "Model path and length constraints", "sc, psc, dpsc in #uscons", "code:uscons"),
    (11, "Identify the externally applied loads", "usl(i) in #usload", "code:usload"),
    (12, "Model the driving forces and torques", "primary records and fpc(i) in #drive",
     "code:drive"),
)
NEEDED = ("Kinematic analysis needs steps 1, 2, 3, 4, 9 and 10; static analysis steps "
          "1, 2, 5, 6 and 11; dynamic analysis all that apply (thesis 2.2).")


def guide_html() -> str:
    rows = "".join(
        f"<tr><td><b>Step {n}</b></td><td><a href='dames:{escape(page)}'>{escape(title)}"
        f"</a></td><td>{escape(what)}</td></tr>" for n, title, what, page in STEPS)
    return (f"<h2>Modeling a mechanism for DAMES</h2><p>The thesis (chapter II, section "
            f"2.2) models a mechanism in twelve steps. Click a step to open the page "
            f"where its data goes.</p><table cellpadding='4'>{rows}</table>"
            f"<p>{escape(NEEDED)}</p><p>Chapter IV describes every record field; hover "
            f"a column header in the numerical data editor for its meaning and unit.</p>")


class GuideDialog(QDialog):
    page_requested = Signal(str)   # a records.KINDS key or 'code:<section>'

    def __init__(self, parent=None):
        super().__init__(parent)
        self.setWindowTitle("DAMES modeling guide")
        self.browser = QTextBrowser()
        self.browser.setOpenLinks(False)
        self.browser.setHtml(guide_html())
        self.browser.anchorClicked.connect(
            lambda url: self.page_requested.emit(url.toString().removeprefix("dames:")))
        layout = QVBoxLayout(self)
        layout.addWidget(self.browser)
        self.resize(760, 520)

"""Side panels: file info and channel, parameters, processing, impact picking, results."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from PySide6 import QtCore, QtGui, QtWidgets

from ..bearings import bearing_from_dict, catalog, save_user_bearing
from ..errors import BearingdxError
from ..lubricant import LUBRICANTS
from ..report import spall_verdict
from ..session import Parameters
from ..sizing import MAX_CALIBRATION_REPLICATES
from .backend import DetectorInfo, ParamSpec

KELVIN = 273.15


class NumberField(QtWidgets.QWidget):
    """A numeric line edit that refuses invalid input at the field and says why.

    ``check(value) -> str | None`` returns the reason a value is refused. An empty field
    means None when ``optional``. ``valueChanged`` is emitted only with accepted values.
    """

    valueChanged = QtCore.Signal(object)

    def __init__(self, unit: str, check: Callable[[float], str | None], optional: bool = False,
                 placeholder: str = "", parent: QtWidgets.QWidget | None = None) -> None:
        super().__init__(parent)
        self.edit = QtWidgets.QLineEdit()
        self.edit.setPlaceholderText(placeholder)
        self.unit = QtWidgets.QLabel(unit)
        self.error = QtWidgets.QLabel("")
        self.error.setStyleSheet("color: #b00020;")
        self.error.setWordWrap(True)
        self.error.hide()
        self._check = check
        self.optional = optional
        self._value: float | None = None
        row = QtWidgets.QHBoxLayout()
        row.setContentsMargins(0, 0, 0, 0)
        row.addWidget(self.edit, 1)
        row.addWidget(self.unit)
        lay = QtWidgets.QVBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.setSpacing(1)
        lay.addLayout(row)
        lay.addWidget(self.error)
        self.edit.editingFinished.connect(self.commit)

    def value(self) -> float | None:
        return self._value

    def reason(self) -> str | None:
        return self.error.text() or None if self.error.isVisible() else None

    def set_value(self, v: float | None, emit: bool = False) -> None:
        self.edit.setText("" if v is None else f"{v:.6g}")
        self._value = v
        self._set_error(None)
        if emit:
            self.valueChanged.emit(v)

    def _set_error(self, msg: str | None) -> None:
        if msg:
            self.error.setText(msg)
            self.error.show()
            self.edit.setStyleSheet("border: 1px solid #b00020;")
            self.edit.setToolTip(msg)
        else:
            self.error.setText("")
            self.error.hide()
            self.edit.setStyleSheet("")
            self.edit.setToolTip("")

    def commit(self) -> bool:
        """Validate the text; keep the previous value and show the reason when refused."""
        text = self.edit.text().strip().replace(",", ".")
        if not text:
            if self.optional:
                changed = self._value is not None
                self._value = None
                self._set_error(None)
                if changed:
                    self.valueChanged.emit(None)
                return True
            self._set_error("a value is required")
            return False
        try:
            v = float(text)
        except ValueError:
            self._set_error(f"{text!r} is not a number")
            return False
        if not math.isfinite(v):
            self._set_error("must be a finite number")
            return False
        msg = self._check(v)
        if msg:
            self._set_error(msg)
            return False
        self._set_error(None)
        if v != self._value:
            self._value = v
            self.valueChanged.emit(v)
        return True


def _range_check(lo: float | None, hi: float | None, lo_open: bool = False,
                 what: str = "value", unit: str = "") -> Callable[[float], str | None]:
    def check(v: float) -> str | None:
        if lo is not None and (v <= lo if lo_open else v < lo):
            return f"{what} must be {'>' if lo_open else '>='} {lo:g} {unit}".strip()
        if hi is not None and v > hi:
            return f"{what} must be <= {hi:g} {unit}".strip()
        return None
    return check


class BearingEditor(QtWidgets.QDialog):
    """Create or edit a bearing; saved to the user catalog (bearings.toml)."""

    def __init__(self, base: dict[str, Any] | None = None,
                 parent: QtWidgets.QWidget | None = None) -> None:
        super().__init__(parent)
        self.setWindowTitle("Bearing editor")
        base = dict(base or {})
        self.fields: dict[str, QtWidgets.QLineEdit] = {}
        form = QtWidgets.QFormLayout()
        self.name = QtWidgets.QLineEdit(str(base.get("name", "my-bearing")))
        form.addRow("name", self.name)
        for key, label in (("n_balls", "number of balls"),
                           ("ball_diameter_mm", "ball diameter (mm)"),
                           ("pitch_diameter_mm", "pitch diameter (mm)"),
                           ("contact_angle_deg", "contact angle (deg)"),
                           ("clearance_um", "radial clearance (um)"),
                           ("f_i", "inner groove factor f_i"),
                           ("f_o", "outer groove factor f_o")):
            v = base.get(key, "")
            edit = QtWidgets.QLineEdit("" if v == "" else f"{v:.6g}")
            self.fields[key] = edit
            form.addRow(label, edit)
        self.error = QtWidgets.QLabel("")
        self.error.setStyleSheet("color: #b00020;")
        self.error.setWordWrap(True)
        buttons = QtWidgets.QDialogButtonBox(QtWidgets.QDialogButtonBox.StandardButton.Save
                                             | QtWidgets.QDialogButtonBox.StandardButton.Cancel)
        buttons.accepted.connect(self.try_accept)
        buttons.rejected.connect(self.reject)
        lay = QtWidgets.QVBoxLayout(self)
        lay.addLayout(form)
        lay.addWidget(self.error)
        lay.addWidget(buttons)
        self.bearing = None

    def data(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for key, edit in self.fields.items():
            text = edit.text().strip()
            if text:
                out[key] = text
        return out

    def try_accept(self) -> bool:
        name = self.name.text().strip()
        if not name:
            self.error.setText("the bearing needs a name")
            return False
        try:
            data = {}
            for k, v in self.data().items():
                try:
                    data[k] = int(v) if k == "n_balls" else float(v)
                except ValueError:
                    raise BearingdxError(f"{k}: {v!r} is not a number") from None
            self.bearing = bearing_from_dict(name, data, origin="GUI bearing editor")
            save_user_bearing(self.bearing)
        except BearingdxError as exc:
            self.error.setText(str(exc))
            return False
        self.accept()
        return True


class ParametersPanel(QtWidgets.QWidget):
    """Bearing, rpm, load, raceway temperatures, lubricant and spall depth; the model
    calibration's simulated records per size and first seed."""

    changed = QtCore.Signal()

    def __init__(self, parent: QtWidgets.QWidget | None = None) -> None:
        super().__init__(parent)
        form = QtWidgets.QFormLayout(self)
        self.bearing = QtWidgets.QComboBox()
        self.bearing.setToolTip("bearing from the built-in and user catalogs")
        self.edit_bearing = QtWidgets.QPushButton("Edit / new...")
        self.edit_bearing.setToolTip("define a custom bearing; it is saved to your catalog")
        row = QtWidgets.QHBoxLayout()
        row.addWidget(self.bearing, 1)
        row.addWidget(self.edit_bearing)
        form.addRow("bearing", row)
        self.rpm = NumberField("rpm", _range_check(0, 1e6, True, "shaft speed", "rpm"),
                               placeholder="from the file")
        self.rpm_source = QtWidgets.QLabel("")
        self.rpm_source.setStyleSheet("color: #555;")
        form.addRow("shaft speed", self.rpm)
        form.addRow("", self.rpm_source)
        self.load = NumberField("N", _range_check(0, 1e7, False, "radial load", "N"))
        form.addRow("radial load", self.load)
        self.t_inner = NumberField("degC", _range_check(-120, 320, False, "temperature",
                                                         "degC"))
        self.t_outer = NumberField("degC", _range_check(-120, 320, False, "temperature",
                                                         "degC"))
        form.addRow("inner raceway T", self.t_inner)
        form.addRow("outer raceway T", self.t_outer)
        self.lubricant = QtWidgets.QComboBox()
        self.lubricant.addItems(sorted(LUBRICANTS))
        form.addRow("lubricant", self.lubricant)
        self.depth = NumberField("mm", _range_check(0, 50, True, "spall depth", "mm"),
                                 optional=True, placeholder="unknown")
        self.depth.setToolTip("needed by the bottoming regime; leave empty if unknown")
        form.addRow("spall depth", self.depth)
        self.cal_replicates = QtWidgets.QSpinBox()
        self.cal_replicates.setRange(1, MAX_CALIBRATION_REPLICATES)
        self.cal_replicates.setSuffix(" runs / size")
        self.cal_replicates.setToolTip(
            "simulated records per candidate size of the model calibration: more cut the "
            "calibration's own scatter, at proportional cost")
        form.addRow("calibration", self.cal_replicates)
        self.cal_seed = QtWidgets.QSpinBox()
        self.cal_seed.setRange(0, 2**31 - 1)
        self.cal_seed.setToolTip("first seed of the calibration's simulated records: another "
                                 "seed shows the calibration's own scatter")
        form.addRow("calibration seed", self.cal_seed)
        self.refresh_bearings()
        for w in (self.rpm, self.load, self.t_inner, self.t_outer, self.depth):
            w.valueChanged.connect(lambda *_: self.changed.emit())
        for w in (self.bearing, self.lubricant):
            w.currentIndexChanged.connect(lambda *_: self.changed.emit())
        for w in (self.cal_replicates, self.cal_seed):
            w.valueChanged.connect(lambda *_: self.changed.emit())
        self.edit_bearing.clicked.connect(self.open_editor)
        self.set_parameters(Parameters())

    def refresh_bearings(self, select: str | None = None) -> None:
        current = select or self.bearing.currentText()
        self.bearing.blockSignals(True)
        self.bearing.clear()
        try:
            names = sorted(catalog())
        except BearingdxError as exc:   # a broken user catalog: built-ins still work
            from ..bearings import BUILTIN
            names = sorted(BUILTIN)
            self.bearing.setToolTip(f"user catalog ignored: {exc}")
        self.bearing.addItems(names)
        if current in names:
            self.bearing.setCurrentText(current)
        self.bearing.blockSignals(False)

    def open_editor(self) -> None:
        try:
            base = catalog()[self.bearing.currentText()].to_dict()
            base["name"] = base["name"] + "-custom"
        except (KeyError, BearingdxError):
            base = {}
        dlg = BearingEditor(base, self)
        if dlg.exec() == QtWidgets.QDialog.DialogCode.Accepted and dlg.bearing is not None:
            self.refresh_bearings(select=dlg.bearing.name)
            self.changed.emit()

    def set_parameters(self, p: Parameters) -> None:
        quiet = (self.bearing, self.lubricant, self.cal_replicates, self.cal_seed)
        for w in quiet:
            w.blockSignals(True)
        if self.bearing.findText(p.bearing) < 0:
            self.refresh_bearings()
        self.bearing.setCurrentText(p.bearing)
        self.lubricant.setCurrentText(p.lubricant)
        self.cal_replicates.setValue(p.calibration_replicates)
        self.cal_seed.setValue(p.calibration_seed)
        for w in quiet:
            w.blockSignals(False)
        self.rpm.set_value(p.rpm)
        self.load.set_value(p.load_n)
        self.t_inner.set_value(p.t_inner_k - KELVIN)
        self.t_outer.set_value(p.t_outer_k - KELVIN)
        self.depth.set_value(None if p.spall_depth_m is None else p.spall_depth_m * 1e3)

    def parameters(self) -> Parameters:
        depth = self.depth.value()
        return Parameters(
            bearing=self.bearing.currentText() or "paper-6205", rpm=self.rpm.value(),
            load_n=self.load.value() if self.load.value() is not None else 500.0,
            t_inner_k=(self.t_inner.value() or 0.0) + KELVIN,
            t_outer_k=(self.t_outer.value() or 0.0) + KELVIN,
            lubricant=self.lubricant.currentText() or "no4106",
            spall_depth_m=None if depth is None else depth * 1e-3,
            calibration_replicates=self.cal_replicates.value(),
            calibration_seed=self.cal_seed.value(),
        )


class ProcessingPanel(QtWidgets.QWidget):
    """Demodulation band (automatic, typed, or clicked on the kurtogram) and CPW / MED."""

    changed = QtCore.Signal()
    kurtogramRequested = QtCore.Signal()

    def __init__(self, parent: QtWidgets.QWidget | None = None) -> None:
        super().__init__(parent)
        form = QtWidgets.QFormLayout(self)
        self.band_label = QtWidgets.QLabel("automatic (backend default)")
        form.addRow("band", self.band_label)
        self.lo = NumberField("Hz", _range_check(0, None, False, "low edge", "Hz"),
                              optional=True, placeholder="auto")
        self.hi = NumberField("Hz", _range_check(0, None, True, "high edge", "Hz"),
                              optional=True, placeholder="auto")
        form.addRow("low edge", self.lo)
        form.addRow("high edge", self.hi)
        self.kurtogram = QtWidgets.QPushButton("Kurtogram: pick band by click")
        self.auto = QtWidgets.QPushButton("Automatic band")
        row = QtWidgets.QHBoxLayout()
        row.addWidget(self.kurtogram)
        row.addWidget(self.auto)
        form.addRow(row)
        self.cpw = QtWidgets.QCheckBox("cepstrum pre-whitening (CPW)")
        self.med = QtWidgets.QCheckBox("minimum entropy deconvolution (MED)")
        form.addRow(self.cpw)
        form.addRow(self.med)
        self.kurtogram.clicked.connect(self.kurtogramRequested.emit)
        self.auto.clicked.connect(lambda: self.set_band(None, emit=True))
        for w in (self.lo, self.hi):
            w.valueChanged.connect(self._typed)
        self.cpw.toggled.connect(lambda *_: self.changed.emit())
        self.med.toggled.connect(lambda *_: self.changed.emit())
        self._band: tuple[float, float] | None = None

    def _typed(self, *_: Any) -> None:
        lo, hi = self.lo.value(), self.hi.value()
        if lo is None or hi is None:
            if lo is None and hi is None:
                self.set_band(None, emit=True)
            return
        if hi <= lo:
            self.hi._set_error("high edge must exceed the low edge")
            return
        self.set_band((lo, hi), emit=True)

    def set_band(self, band: tuple[float, float] | None, emit: bool = False) -> None:
        self._band = band
        self.band_label.setText("automatic (backend default)" if band is None
                                else f"{band[0]:.0f} - {band[1]:.0f} Hz")
        self.lo.set_value(None if band is None else band[0])
        self.hi.set_value(None if band is None else band[1])
        if emit:
            self.changed.emit()

    def band(self) -> tuple[float, float] | None:
        return self._band


def _param_widget(spec: ParamSpec) -> QtWidgets.QWidget:
    """An editor for one typed detector parameter (a default of None means 'automatic')."""
    tip = spec.description + (f" [{spec.unit}]" if spec.unit else "")
    bounds = []
    if spec.minimum is not None:
        bounds.append(f">= {spec.minimum:g}")
    if spec.maximum is not None:
        bounds.append(f"<= {spec.maximum:g}")
    if bounds:
        tip += " (" + ", ".join(bounds) + ")"
    if spec.choices:
        w = QtWidgets.QComboBox()
        w.addItems([str(c) for c in spec.choices])
        if spec.default is not None:
            w.setCurrentText(str(spec.default))
    elif spec.type is bool:
        w = QtWidgets.QCheckBox()
        w.setChecked(bool(spec.default))
    elif spec.type is int and spec.default is not None:
        w = QtWidgets.QSpinBox()
        w.setRange(int(spec.minimum) if spec.minimum is not None else -10**9,
                   int(spec.maximum) if spec.maximum is not None else 10**9)
        w.setValue(int(spec.default))
        if spec.unit:
            w.setSuffix(f" {spec.unit}")
    elif spec.type is float and spec.default is not None:
        w = QtWidgets.QDoubleSpinBox()
        w.setDecimals(6)
        w.setRange(float(spec.minimum) if spec.minimum is not None else -1e12,
                   float(spec.maximum) if spec.maximum is not None else 1e12)
        w.setValue(float(spec.default))
        if spec.unit:
            w.setSuffix(f" {spec.unit}")
    else:   # str, tuples of floats, and numbers whose default is "automatic"
        default = spec.default
        if isinstance(default, tuple | list):
            default = ", ".join(f"{v:g}" for v in default)
        w = QtWidgets.QLineEdit("" if default is None else str(default))
        w.setPlaceholderText("automatic" if spec.default is None else "")
    w.setToolTip(tip)
    return w


def _param_value(spec: ParamSpec, w: QtWidgets.QWidget) -> Any:
    """The widget's value; None for an empty 'automatic' field (the detector decides)."""
    if isinstance(w, QtWidgets.QComboBox):
        text = w.currentText()
        for c in spec.choices or ():
            if str(c) == text:
                return c
        return text
    if isinstance(w, QtWidgets.QCheckBox):
        return w.isChecked()
    if isinstance(w, QtWidgets.QSpinBox | QtWidgets.QDoubleSpinBox):
        return w.value()
    text = w.text().strip()
    if not text:
        return None
    if spec.type is float:
        try:
            return float(text)
        except ValueError:
            raise BearingdxError(f"detector parameter {spec.name}: {text!r} is not a "
                                 "number") from None
    if spec.type is int:
        try:
            return int(text)
        except ValueError:
            raise BearingdxError(f"detector parameter {spec.name}: {text!r} is not an "
                                 "integer") from None
    if spec.type is tuple:
        try:
            return tuple(float(v) for v in text.replace(",", " ").split())
        except ValueError:
            raise BearingdxError(f"detector parameter {spec.name}: {text!r} is not a list "
                                 "of numbers") from None
    return text


class PickingPanel(QtWidgets.QWidget):
    """Detector choice and its generated parameter form; per-pass A/C table and edit tools."""

    detectRequested = QtCore.Signal()
    rowSelected = QtCore.Signal(int)

    def __init__(self, parent: QtWidgets.QWidget | None = None) -> None:
        super().__init__(parent)
        lay = QtWidgets.QVBoxLayout(self)
        self.detector = QtWidgets.QComboBox()
        self.detector.setModel(QtGui.QStandardItemModel(self.detector))
        lay.addWidget(QtWidgets.QLabel("detector"))
        lay.addWidget(self.detector)
        self.description = QtWidgets.QLabel("")
        self.description.setWordWrap(True)
        self.description.setStyleSheet("color: #555;")
        lay.addWidget(self.description)
        self.form_box = QtWidgets.QWidget()
        self.form = QtWidgets.QFormLayout(self.form_box)
        self.form.setContentsMargins(0, 0, 0, 0)
        lay.addWidget(self.form_box)
        self.detect = QtWidgets.QPushButton("Auto-detect A/C")
        lay.addWidget(self.detect)
        tools = QtWidgets.QHBoxLayout()
        self.add_mode = QtWidgets.QToolButton()
        self.add_mode.setText("Add by click")
        self.add_mode.setCheckable(True)
        self.add_mode.setToolTip("when on, a click on the time view adds a pass there "
                                 "(Ctrl+click adds one at any time)")
        self.snap = QtWidgets.QToolButton()
        self.snap.setText("Snap")
        self.snap.setToolTip("snap the selected pass: A to the nearest onset, C to the "
                             "nearest extremum")
        self.delete = QtWidgets.QToolButton()
        self.delete.setText("Delete")
        self.delete.setToolTip("delete the selected pass (Del)")
        for b in (self.add_mode, self.snap, self.delete):
            tools.addWidget(b)
        tools.addStretch(1)
        lay.addLayout(tools)
        self.table = QtWidgets.QTableWidget(0, 4)
        self.table.setHorizontalHeaderLabels(["pass", "A (s)", "C (s)", "dt (ms)"])
        self.table.verticalHeader().hide()
        self.table.horizontalHeader().setSectionResizeMode(
            QtWidgets.QHeaderView.ResizeMode.ResizeToContents)
        self.table.setSelectionBehavior(QtWidgets.QAbstractItemView.SelectionBehavior.SelectRows)
        self.table.setSelectionMode(QtWidgets.QAbstractItemView.SelectionMode.SingleSelection)
        self.table.setEditTriggers(QtWidgets.QAbstractItemView.EditTrigger.NoEditTriggers)
        lay.addWidget(self.table, 1)
        self.detect.clicked.connect(self.detectRequested.emit)
        self.detector.currentIndexChanged.connect(self._detector_changed)
        self.table.itemSelectionChanged.connect(self._row_changed)
        self.infos: list[DetectorInfo] = []
        self.widgets: dict[str, tuple[ParamSpec, QtWidgets.QWidget]] = {}

    def set_detectors(self, infos: list[DetectorInfo], unavailable: str | None = None) -> None:
        """List the detectors (broken plugins disabled, with their error as tooltip); the
        current choice and its form values survive a refresh."""
        keep = self.current()
        keep_values = self.values() if keep is not None else {}
        self.infos = list(infos)
        model: QtGui.QStandardItemModel = self.detector.model()
        self.detector.blockSignals(True)
        model.clear()
        first_ok = None
        for i, info in enumerate(self.infos):
            label = info.name if info.error is None else f"{info.name} (disabled)"
            item = QtGui.QStandardItem(label)
            if info.error is not None:
                item.setEnabled(False)
                item.setToolTip(f"plugin failed to load: {info.error}")
            else:
                item.setToolTip(info.description)
                first_ok = i if first_ok is None else first_ok
            model.appendRow(item)
        self.detector.blockSignals(False)
        if unavailable:
            self.detect.setEnabled(False)
            self.detect.setToolTip(unavailable)
            self.description.setText(unavailable)
        if keep is not None and self.select_detector(keep.name):
            self._detector_changed(self.detector.currentIndex())
            self.set_values(keep_values)
        elif first_ok is not None:
            self.detector.setCurrentIndex(first_ok)
            self._detector_changed(first_ok)

    def current(self) -> DetectorInfo | None:
        i = self.detector.currentIndex()
        return self.infos[i] if 0 <= i < len(self.infos) else None

    def select_detector(self, name: str) -> bool:
        for i, info in enumerate(self.infos):
            if info.name == name and info.error is None:
                self.detector.setCurrentIndex(i)
                return True
        return False

    def _detector_changed(self, index: int) -> None:
        while self.form.rowCount():
            self.form.removeRow(0)
        self.widgets = {}
        info = self.current()
        if info is None:
            return
        self.description.setText(info.description if info.error is None
                                 else f"disabled: {info.error}")
        self.detect.setEnabled(info.error is None)
        for spec in info.parameters:
            w = _param_widget(spec)
            label = spec.name + (f" ({spec.unit})" if spec.unit else "")
            self.form.addRow(label, w)
            self.widgets[spec.name] = (spec, w)

    def values(self) -> dict[str, Any]:
        return {name: _param_value(spec, w) for name, (spec, w) in self.widgets.items()}

    def set_values(self, values: dict[str, Any]) -> None:
        for name, v in values.items():
            if name not in self.widgets:
                continue
            _, w = self.widgets[name]
            if isinstance(w, QtWidgets.QComboBox):
                w.setCurrentText(str(v))
            elif isinstance(w, QtWidgets.QCheckBox):
                w.setChecked(bool(v))
            elif isinstance(w, QtWidgets.QSpinBox):
                w.setValue(int(v))
            elif isinstance(w, QtWidgets.QDoubleSpinBox):
                w.setValue(float(v))
            elif v is None:
                w.setText("")
            elif isinstance(v, tuple | list):
                w.setText(", ".join(f"{e:g}" for e in v))
            else:
                w.setText(str(v))

    def set_picks(self, picks: list[tuple[float, float]], selected: int | None) -> None:
        self.table.blockSignals(True)
        self.table.setRowCount(len(picks))
        for i, (a, c) in enumerate(picks):
            for j, text in enumerate((str(i + 1), f"{a:.6f}", f"{c:.6f}",
                                      f"{(c - a) * 1e3:.4f}")):
                item = QtWidgets.QTableWidgetItem(text)
                item.setTextAlignment(QtCore.Qt.AlignmentFlag.AlignRight
                                      | QtCore.Qt.AlignmentFlag.AlignVCenter)
                self.table.setItem(i, j, item)
        if selected is not None and selected < len(picks):
            self.table.selectRow(selected)
        else:
            self.table.clearSelection()
        self.table.blockSignals(False)

    def selected_row(self) -> int | None:
        rows = self.table.selectionModel().selectedRows()
        return rows[0].row() if rows else None

    def _row_changed(self) -> None:
        r = self.selected_row()
        if r is not None:
            self.rowSelected.emit(r)


class ResultsPanel(QtWidgets.QWidget):
    """Spall size +- uncertainty, regime, resolvability, Table-5 comparison, warnings."""

    def __init__(self, curve_view: QtWidgets.QWidget,
                 parent: QtWidgets.QWidget | None = None) -> None:
        super().__init__(parent)
        self.size = QtWidgets.QLabel("no result yet")
        font = self.size.font()
        font.setPointSize(font.pointSize() + 4)
        font.setBold(True)
        self.size.setFont(font)
        self.details = QtWidgets.QLabel("")
        self.details.setWordWrap(True)
        self.calibrated = QtWidgets.QLabel("")
        self.calibrated.setWordWrap(True)
        self.calibrated.setStyleSheet("color: #a05000;")
        self.details.setTextInteractionFlags(QtCore.Qt.TextInteractionFlag.TextSelectableByMouse)
        self.table = QtWidgets.QTableWidget(0, 6)
        self.table.setHorizontalHeaderLabels(
            ["fault", "theory\n(Hz)", "simulated\n(Hz)", "measured\n(Hz)",
             "sim vs\ntheory (%)", "sim vs\nmeasured (%)"])
        self.table.verticalHeader().hide()
        self.table.horizontalHeader().setSectionResizeMode(
            QtWidgets.QHeaderView.ResizeMode.ResizeToContents)
        self.table.setEditTriggers(QtWidgets.QAbstractItemView.EditTrigger.NoEditTriggers)
        self.comparison_note = QtWidgets.QLabel("")
        self.comparison_note.setWordWrap(True)
        self.warnings = QtWidgets.QListWidget()
        self.warnings.setWordWrap(True)
        self.warnings.setMaximumHeight(110)
        left = QtWidgets.QVBoxLayout()
        left.addWidget(self.size)
        left.addWidget(self.details)
        left.addWidget(self.calibrated)
        left.addWidget(QtWidgets.QLabel("fault frequencies (paper Table 5 form)"))
        left.addWidget(self.table, 1)
        left.addWidget(self.comparison_note)
        left.addWidget(QtWidgets.QLabel("warnings"))
        left.addWidget(self.warnings)
        lay = QtWidgets.QHBoxLayout(self)
        box = QtWidgets.QWidget()
        box.setLayout(left)
        lay.addWidget(box, 1)
        lay.addWidget(curve_view, 1)

    def set_sizing(self, r: dict[str, Any] | None, error: str | None = None) -> None:
        if r is None:
            self.size.setText("no result yet" if error is None else "no size")
            self.details.setText(error or "")
            return
        self.size.setText(spall_verdict(r))
        lines = [
            f"regime: {r.get('regime') or 'n/a'}; method: {r.get('method') or 'n/a'}; "
            f"cage speed from {r.get('cage_speed_from') or 'n/a'}",
            f"interval used: {r['dt_s'] * 1e3:.4f} ms ({r.get('interval_source', '')})"
            if r.get("dt_s") is not None else "interval: n/a",
            f"passes: {r.get('n_passes')}; per-pass median dt = "
            f"{r['dt_median_s'] * 1e3:.4f} ms, spread (std) = {r['dt_std_s'] * 1e3:.4f} ms",
            "resolvable: " + ({True: "yes", False: "no", None: "n/a"}[r.get("resolvable")])
            + (f"; smallest resolvable length {r['min_resolvable_mm']:.3g} mm"
               if r.get("min_resolvable_mm") is not None else ""),
        ]
        budget = {k: v for k, v in (r.get("uncertainty_components_mm") or {}).items()
                  if v is not None}
        if budget:
            lines.append("uncertainty budget (1 sigma): " + ", ".join(
                f"{k.replace('_', ' ')} {v * 1e3:.3g} um" for k, v in budget.items()))
        self.details.setText("\n".join(lines))

    def set_comparison(self, rows: list[dict[str, Any]]) -> None:
        self.table.setRowCount(len(rows))

        def fmt(v: Any, nd: int = 2) -> str:
            return "-" if v is None else f"{v:.{nd}f}"
        for i, row in enumerate(rows):
            vals = [row["fault"].upper(), fmt(row["theory_hz"]), fmt(row["simulated_hz"]),
                    fmt(row["measured_hz"]), fmt(row["sim_vs_theory_pct"]),
                    fmt(row["sim_vs_measured_pct"])]
            for j, v in enumerate(vals):
                item = QtWidgets.QTableWidgetItem(v)
                item.setToolTip(row.get("source", ""))
                self.table.setItem(i, j, item)
        core = next((r for r in rows if "spectral_correlation" in r), None)
        if core is None:
            self.comparison_note.setText("")
        else:
            def fl(v: list[float]) -> str:
                return ", ".join("-" if x is None or x != x else f"{x:.2f}" for x in v)
            corr = core.get("spectral_correlation")
            self.comparison_note.setText(
                f"BPFO harmonic ratios (2x..): measured {fl(core['harmonic_ratios_measured'])};"
                f" simulated {fl(core['harmonic_ratios_simulated'])}; spectral correlation "
                + ("-" if corr is None else f"{corr:.3f}"))

    def set_warnings(self, warnings: list[str]) -> None:
        self.warnings.clear()
        self.warnings.addItems(warnings or ["none"])

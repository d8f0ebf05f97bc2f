"""The main window: files, parameters, views, picking with undo/redo, results, physics, export.

Every action goes through :mod:`bearingdx.gui.backend`, i.e. the same headless API the CLI
uses; actions whose backend is missing are disabled with the reason as tooltip. User errors
(:class:`~bearingdx.errors.BearingdxError`) appear as dialogs; the window keeps working.
"""

from __future__ import annotations

import gc
import math
import os
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from pyqtgraph.util.garbage_collector import GarbageCollector
from PySide6 import QtCore, QtGui, QtWidgets

from .. import session as sessmod
from ..errors import BearingdxError
from ..kinematics import fault_frequencies
from ..report import spall_verdict
from ..session import Parameters, Processing, Session
from ..signal import Signal
from . import backend
from .panels import ParametersPanel, PickingPanel, ProcessingPanel, ResultsPanel
from .samples import list_samples, sample_dirs
from .settings import Settings
from .views import CurveView, KurtogramView, SpectrumView, TEHLView, TimeView
from .worker import Job

SIGNAL_FILTER = ("Signals (*.h5 *.hdf5 *.csv *.txt *.wav *.mat *.tdms *.uff *.unv);;"
                 "All files (*)")
SESSION_FILTER = f"bearingdx sessions (*{sessmod.SUFFIX} *.h5);;All files (*)"
AUTOSAVE_MS = 60_000


def tehl_summary(s: dict[str, Any]) -> str:
    """One paragraph of the TEHL result with units."""
    def g(key: str, scale: float, fmt: str, unit: str) -> str:
        v = s.get(key)
        return "n/a" if v is None else f"{v * scale:{fmt}} {unit}"
    return (f"{s.get('race', '')} race contact: ball load Q = {g('ball_load_n', 1, '.1f', 'N')}, "
            f"u_mean = {g('u_mean_m_s', 1, '.3f', 'm/s')}, T_surface = "
            f"{g('T_surface_k', 1, '.1f', 'K')}; p_max = {g('p_max_pa', 1e-9, '.3f', 'GPa')} "
            f"(Hertz {g('hertz_p_max_pa', 1e-9, '.3f', 'GPa')}), h_central = "
            f"{g('h_central_m', 1e9, '.1f', 'nm')}, h_min = {g('h_min_m', 1e9, '.1f', 'nm')}, "
            f"max temperature rise = {g('temperature_rise_max_k', 1, '.2f', 'K')}; "
            f"grid {s.get('grid')}, {'converged' if s.get('converged') else 'NOT converged'} "
            f"(residual {g('residual', 1, '.2g', '')}), {g('wall_s', 1, '.1f', 's')}")


class PicksCommand(QtGui.QUndoCommand):
    """Replace the whole pick list (undo restores the previous list)."""

    def __init__(self, window: MainWindow, old: list[tuple[float, float]],
                 new: list[tuple[float, float]], text: str) -> None:
        super().__init__(text)
        self.window, self.old, self.new = window, list(old), list(new)

    def redo(self) -> None:
        self.window._apply_picks(self.new)

    def undo(self) -> None:
        self.window._apply_picks(self.old)


class MainWindow(QtWidgets.QMainWindow):
    """The bearingdx analyst window."""

    resultChanged = QtCore.Signal(object)
    _open_windows = 0          # automatic garbage collection resumes when the last one closes

    def __init__(self, settings: Settings | None = None, autosave: bool = True) -> None:
        super().__init__()
        # Cyclic garbage holding Qt objects must be finalised in the GUI thread: a collection
        # triggered inside a worker (numba compiles allocate a lot) can destroy Qt objects
        # there and deadlock against the event loop. Automatic collection is off while the
        # window lives and runs on a GUI-thread timer instead.
        self._gc = GarbageCollector(interval=1.0)
        MainWindow._open_windows += 1
        self.setWindowTitle("bearingdx")
        self.setAcceptDrops(True)
        self.settings = settings or Settings()
        self.session = Session()
        self.signal: Signal | None = None
        self.x: np.ndarray | None = None          # current channel, float64
        self.spectrum: backend.Spectrum | None = None
        self.reference: Signal | None = None
        self.ref_spectrum: backend.Spectrum | None = None
        self.kurtogram: Any = None                 # bearingdx.kurtogram.Kurtogram
        self.sizing: dict[str, Any] | None = None
        self.warnings: list[str] = []
        self.tehl: backend.TEHLFields | None = None
        self.detector_warnings: list[str] = []
        self.reference_warnings: list[str] = []
        self.calibrated: dict[str, Any] | None = None
        self.job: Job | None = None
        self._loading = False
        self.undo_stack = QtGui.QUndoStack(self)
        self.undo_stack.cleanChanged.connect(self._update_title)

        self._build_views()
        self._build_docks()
        self._build_actions()
        self._build_menus()
        self._build_status()
        self._connect()
        self._refresh_features()
        self._restore_settings()

        self.autosave_timer = QtCore.QTimer(self)
        self.autosave_timer.setInterval(AUTOSAVE_MS)
        self.autosave_timer.timeout.connect(self.autosave)
        if autosave:
            self.autosave_timer.start()

    # construction -------------------------------------------------------------------------
    def _build_views(self) -> None:
        self.tabs = QtWidgets.QTabWidget()
        self.time_view = TimeView()
        self.spectrum_view = SpectrumView()
        self.kurtogram_view = KurtogramView()
        self.curve_view = CurveView()
        self.results_panel = ResultsPanel(self.curve_view)
        self.tehl_view = TEHLView()
        self.tabs.addTab(self.time_view, "Time")
        self.tabs.addTab(self.spectrum_view, "Envelope spectrum")
        self.tabs.addTab(self.kurtogram_view, "Kurtogram")
        self.tabs.addTab(self.results_panel, "Results")
        self.tabs.addTab(self.tehl_view, "TEHL contact")
        self.setCentralWidget(self.tabs)
        self._spectrum_dirty = False
        self.tabs.currentChanged.connect(lambda *_: self._guarded(self._tab_changed))

    def _dock(self, title: str, widget: QtWidgets.QWidget, area) -> QtWidgets.QDockWidget:
        dock = QtWidgets.QDockWidget(title, self)
        dock.setObjectName(title.replace(" ", "_"))
        scroll = QtWidgets.QScrollArea()
        scroll.setWidgetResizable(True)
        scroll.setWidget(widget)
        dock.setWidget(scroll)
        self.addDockWidget(area, dock)
        return dock

    def _build_docks(self) -> None:
        info = QtWidgets.QWidget()
        form = QtWidgets.QFormLayout(info)
        self.channel = QtWidgets.QComboBox()
        self.channel.setToolTip("channel analysed")
        self.meta = QtWidgets.QLabel("no file open - File > Open, drag a file here, or "
                                     "File > Samples")
        self.meta.setWordWrap(True)
        self.meta.setTextInteractionFlags(QtCore.Qt.TextInteractionFlag.TextSelectableByMouse)
        form.addRow("channel", self.channel)
        form.addRow(self.meta)
        self.params_panel = ParametersPanel()
        left = QtWidgets.QWidget()
        ll = QtWidgets.QVBoxLayout(left)
        box1 = QtWidgets.QGroupBox("File")
        QtWidgets.QVBoxLayout(box1).addWidget(info)
        box2 = QtWidgets.QGroupBox("Parameters")
        QtWidgets.QVBoxLayout(box2).addWidget(self.params_panel)
        self.processing_panel = ProcessingPanel()
        box3 = QtWidgets.QGroupBox("Processing")
        QtWidgets.QVBoxLayout(box3).addWidget(self.processing_panel)
        for b in (box1, box2, box3):
            ll.addWidget(b)
        ll.addStretch(1)
        self.left_dock = self._dock("Setup", left, QtCore.Qt.DockWidgetArea.LeftDockWidgetArea)
        self.picking_panel = PickingPanel()
        self.live_result = QtWidgets.QLabel("")
        self.live_result.setWordWrap(True)
        font = self.live_result.font()
        font.setBold(True)
        self.live_result.setFont(font)
        right = QtWidgets.QWidget()
        rl = QtWidgets.QVBoxLayout(right)
        rl.addWidget(self.picking_panel, 1)
        rl.addWidget(self.live_result)
        self.right_dock = self._dock("Impacts", right,
                                     QtCore.Qt.DockWidgetArea.RightDockWidgetArea)

    def _action(self, text: str, slot: Callable[[], Any], shortcut: Any = None,
                tip: str = "") -> QtGui.QAction:
        act = QtGui.QAction(text, self)
        if shortcut is not None:
            act.setShortcut(QtGui.QKeySequence(shortcut))
        act.setToolTip(tip or text)
        act.setStatusTip(tip or text)
        act.triggered.connect(lambda *_: self._guarded(slot))
        self.addAction(act)
        return act

    def _build_actions(self) -> None:
        K = QtGui.QKeySequence.StandardKey
        self.act_open = self._action("&Open signal...", self.open_dialog, K.Open)
        self.act_open_session = self._action("Open &session...", self.open_session_dialog,
                                             "Ctrl+Shift+O")
        self.act_save_session = self._action("&Save session...", self.save_session_dialog,
                                             K.Save)
        self.act_export_html = self._action("HTML report...", self.export_html_dialog)
        self.act_export_json = self._action("JSON...", self.export_json_dialog, "Ctrl+J")
        self.act_export_rrd = self._action("Rerun .rrd...", self.export_rrd_dialog)
        self.act_export_png = self._action("PNG of the current view...", self.export_png_dialog,
                                           "Ctrl+P")
        self.act_quit = self._action("&Quit", self.close, K.Quit)
        self.act_undo = self.undo_stack.createUndoAction(self, "&Undo")
        self.act_undo.setShortcut(QtGui.QKeySequence(K.Undo))
        self.act_redo = self.undo_stack.createRedoAction(self, "&Redo")
        self.act_redo.setShortcuts([QtGui.QKeySequence(K.Redo),
                                    QtGui.QKeySequence("Ctrl+Shift+Z")])
        self.act_delete = self._action("Delete selected pass", self.delete_selected,
                                       K.Delete)
        self.act_snap = self._action("Snap selected pass", self.snap_selected, "S")
        self.act_snap_all = self._action("Snap all passes", self.snap_all, "Shift+S")
        self.act_add_mode = self._action("Add passes by click", lambda: None, "A")
        self.act_add_mode.setCheckable(True)
        self.act_clear = self._action("Clear all passes", self.clear_picks)
        self.act_view_all = self._action("View &all", self.view_all, "Ctrl+0",
                                         "zoom out to the whole signal / spectrum")
        self.act_detect = self._action("Auto-&detect A/C", self.detect, "Ctrl+D")
        self.act_kurtogram = self._action("&Kurtogram", self.compute_kurtogram, "Ctrl+K")
        self.act_calibrate = self._action(
            "&Model-calibrated size", self.calibrate, "Ctrl+M",
            "simulate candidate sizes, run the same detector, invert the Delta-t(L) curve")
        self.act_simulate = self._action("Simulate &reference", self.simulate_reference,
                                         "Ctrl+R")
        self.act_tehl = self._action("&TEHL contact", self.tehl_contact, "Ctrl+T")
        self.act_cancel = self._action("Cancel running job", self.cancel_job, "Esc")
        self.act_cancel.setEnabled(False)
        self.act_about = self._action("About bearingdx", self.about)

    def _build_menus(self) -> None:
        mb = self.menuBar()
        m = mb.addMenu("&File")
        m.addAction(self.act_open)
        self.recent_menu = m.addMenu("Open &recent")
        self.samples_menu = m.addMenu("Sa&mples")
        m.addSeparator()
        m.addAction(self.act_open_session)
        m.addAction(self.act_save_session)
        exp = m.addMenu("&Export")
        for a in (self.act_export_html, self.act_export_json, self.act_export_rrd,
                  self.act_export_png):
            exp.addAction(a)
        m.addSeparator()
        m.addAction(self.act_quit)
        e = mb.addMenu("&Edit")
        for a in (self.act_undo, self.act_redo, None, self.act_add_mode, self.act_snap,
                  self.act_snap_all, self.act_delete, self.act_clear):
            e.addSeparator() if a is None else e.addAction(a)
        v = mb.addMenu("&View")
        v.addAction(self.act_view_all)
        v.addAction(self.left_dock.toggleViewAction())
        v.addAction(self.right_dock.toggleViewAction())
        an = mb.addMenu("&Analysis")
        for a in (self.act_kurtogram, self.act_detect, self.act_calibrate):
            an.addAction(a)
        ph = mb.addMenu("&Physics")
        for a in (self.act_simulate, self.act_tehl, self.act_cancel):
            ph.addAction(a)
        h = mb.addMenu("&Help")
        h.addAction(self.act_about)
        self._fill_recent()
        self._fill_samples()

    def _build_status(self) -> None:
        sb = self.statusBar()
        self.progress = QtWidgets.QProgressBar()
        self.progress.setRange(0, 1000)
        self.progress.setMaximumWidth(260)
        self.progress.hide()
        self.progress_label = QtWidgets.QLabel("")
        self.cancel_button = QtWidgets.QPushButton("Cancel")
        self.cancel_button.hide()
        self.cancel_button.clicked.connect(self.cancel_job)
        sb.addPermanentWidget(self.progress_label)
        sb.addPermanentWidget(self.progress)
        sb.addPermanentWidget(self.cancel_button)

    def _connect(self) -> None:
        self.channel.currentIndexChanged.connect(lambda *_: self._guarded(self._channel_changed))
        self.params_panel.changed.connect(lambda: self._guarded(self._parameters_changed))
        self.processing_panel.changed.connect(lambda: self._guarded(self._processing_changed))
        self.processing_panel.kurtogramRequested.connect(
            lambda: self._guarded(self.compute_kurtogram))
        self.kurtogram_view.cellClicked.connect(
            lambda r, c: self._guarded(lambda: self._kurtogram_clicked(r, c)))
        pp = self.picking_panel
        pp.detectRequested.connect(lambda: self._guarded(self.detect))
        pp.add_mode.toggled.connect(self.act_add_mode.setChecked)
        self.act_add_mode.toggled.connect(pp.add_mode.setChecked)
        pp.snap.clicked.connect(lambda: self._guarded(self.snap_selected))
        pp.delete.clicked.connect(lambda: self._guarded(self.delete_selected))
        pp.rowSelected.connect(self._select_pass)
        tv = self.time_view
        tv.markerMoving.connect(self._marker_moving)
        tv.markerMoved.connect(lambda i, w, t: self._guarded(lambda: self._marker_moved(i, w, t)))
        tv.markerClicked.connect(lambda i, _w: self._select_pass(i))
        tv.plotClicked.connect(lambda t: self._guarded(lambda: self._plot_clicked(t)))

    def _refresh_features(self, detectors: bool = True) -> None:
        """Enable each action whose backend exists; otherwise say why in its tooltip (and
        list the registered detectors, broken plugins disabled)."""
        def gate(action_or_widget, name: str, text: str) -> None:
            ok, why = backend.feature(name)
            action_or_widget.setEnabled(ok)
            action_or_widget.setToolTip(text if ok else why)
            if isinstance(action_or_widget, QtGui.QAction):
                action_or_widget.setStatusTip(text if ok else why)
        gate(self.act_open, "io", "open a signal file")
        gate(self.act_kurtogram, "kurtogram", "Antoni's fast kurtogram; click a cell to "
                                              "choose the band")
        gate(self.processing_panel.kurtogram, "kurtogram", "compute the fast kurtogram")
        gate(self.processing_panel.cpw, "cpw", "cepstrum pre-whitening before the envelope")
        gate(self.processing_panel.med, "med", "minimum entropy deconvolution before the "
                                               "envelope")
        gate(self.act_detect, "detectors", "run the selected detector")
        gate(self.act_simulate, "simulate", "simulate a reference signal at these conditions "
                                            "and the estimated size")
        gate(self.act_tehl, "tehl", "solve the TEHL contact of the heaviest-loaded ball")
        gate(self.act_export_html, "report", "self-contained HTML report")
        gate(self.act_calibrate, "analysis", "simulate candidate sizes, run the same "
                                             "detector, invert the Delta-t(L) curve")
        gate(self.act_export_rrd, "rerun", "Rerun recording of the analysis")
        if detectors:
            ok, why = backend.feature("detectors")
            self.picking_panel.set_detectors(backend.detectors() if ok else [],
                                             None if ok else why)

    # helpers ------------------------------------------------------------------------------
    def _guarded(self, fn: Callable[[], Any]) -> Any:
        """Run a slot; user errors and bugs become dialogs, the window stays usable."""
        try:
            return fn()
        except BearingdxError as exc:
            self.error(str(exc))
        except Exception as exc:
            self.error(f"Unexpected error ({type(exc).__name__}): {exc}",
                       detail=traceback.format_exc())
        return None

    def error(self, message: str, detail: str | None = None, title: str = "bearingdx") -> None:
        self.statusBar().showMessage(message.splitlines()[0][:200], 10000)
        if detail:
            box = QtWidgets.QMessageBox(QtWidgets.QMessageBox.Icon.Critical, title, message,
                                        QtWidgets.QMessageBox.StandardButton.Ok, self)
            box.setDetailedText(detail)
            box.exec()
        else:
            QtWidgets.QMessageBox.critical(self, title, message)

    def info(self, message: str) -> None:
        self.statusBar().showMessage(message, 8000)

    @QtCore.Slot()
    def _update_title(self, *_: Any) -> None:
        name = Path(self.session.source).name if self.session.source else "no file"
        dirty = "" if self.undo_stack.isClean() else " *"
        self.setWindowTitle(f"bearingdx - {name}{dirty}")

    def rpm(self) -> float | None:
        p = self.session.parameters
        if p.rpm is not None:
            return p.rpm
        return self.signal.rpm if self.signal is not None else None

    def _require_signal(self) -> Signal:
        if self.signal is None or self.x is None:
            raise BearingdxError("open a signal first (File > Open, or drag a file here)")
        return self.signal

    def _require_rpm(self) -> float:
        rpm = self.rpm()
        if rpm is None:
            raise BearingdxError("the shaft speed is unknown: the file does not give it; "
                                 "enter it in Parameters > shaft speed")
        return rpm

    # files --------------------------------------------------------------------------------
    def open_dialog(self) -> None:
        start = self.settings.get_str("paths/last_dir", str(Path.home()))
        path, _ = QtWidgets.QFileDialog.getOpenFileName(self, "Open signal", start,
                                                        SIGNAL_FILTER)
        if path:
            self.open_file(path)

    def open_file(self, path: str | os.PathLike[str], channel: str | None = None,
                  fs: float | None = None) -> bool:
        """Read a file (all channels); shows an error dialog and returns False on failure."""
        path = str(path)
        try:
            sig = backend.load_signal(path, fs=fs)
        except BearingdxError as exc:
            self.error(str(exc), title="Cannot open file")
            return False
        except Exception as exc:  # a reader bug: still never a crash
            self.error(f"{path}: could not be read ({type(exc).__name__}: {exc})",
                       detail=traceback.format_exc(), title="Cannot open file")
            return False
        self.set_signal(sig, path, channel=channel)
        self.session.fs_override = fs
        self.settings.set("paths/last_dir", str(Path(path).parent))
        self.settings.add_recent(str(Path(path).resolve()))
        self._fill_recent()
        return True

    def set_signal(self, sig: Signal, source: str | None = None, channel: str | None = None,
                   keep_session: bool = False) -> None:
        """Show ``sig``; a new file starts a fresh set of picks unless ``keep_session``."""
        self.signal = sig
        if not keep_session:
            self.session.source = source
            self.session.picks = []
            self.session.pass_period_s = None
            self.session.detected_picks = []
            self.session.detector_dt_s = None
            self.session.detector_dt_stderr_s = None
            self.session.detector_dt_std_s = None
            self.session.detector_dt_systematic_s = None
            self.session.detector_dt_resolution_s = None
            self.session.results = {}
            self.undo_stack.clear()
            self.reference = None
            self.ref_spectrum = None
            self.kurtogram = None
            self.detector_warnings = []
            self.reference_warnings = []
            self.calibrated = None
            self.spectrum_view.set_reference(None, None)
        self._loading = True
        try:
            self.channel.clear()
            self.channel.addItems([f"{c} [{u}]" if u else c
                                   for c, u in zip(sig.channels, sig.units, strict=True)])
            idx = sig.channel_index(channel) if channel is not None else 0
            self.channel.setCurrentIndex(idx)
            # rpm prefilled from the file, unless the session says otherwise
            if not keep_session:
                self.session.parameters = Parameters(**{
                    **self.params_panel.parameters().__dict__, "rpm": sig.rpm})
                self.params_panel.set_parameters(self.session.parameters)
            self.params_panel.rpm_source.setText(
                f"file says {sig.rpm:g} rpm" if sig.rpm is not None
                else "the file gives no speed: enter it")
        finally:
            self._loading = False
        self._channel_changed()
        self._update_title()

    def _channel_changed(self) -> None:
        if self._loading or self.signal is None:
            return
        sig = self.signal
        i = max(self.channel.currentIndex(), 0)
        self.session.channel = sig.channels[i]
        self.x = sig.channel(i)
        self._show_meta()
        self.time_view.set_data(sig.start_time, sig.fs, self.x, sig.units[i], sig.channels[i])
        self.time_view.set_picks(self.session.picks)
        self._update_fault_lines()
        self.recompute_spectrum()
        self.update_results()

    def _show_meta(self) -> None:
        sig = self.signal
        info = backend.signal_info(sig)
        rpm = self.rpm()
        file_rpm = f"{sig.rpm:g} (from file)" if sig.rpm is not None else "not in file"
        self.meta.setText(
            f"{Path(self.session.source).name if self.session.source else '(in memory)'}\n"
            f"fs = {info['fs_hz']:g} Hz, duration = {info['duration_s']:.4g} s "
            f"({info['n_samples']:,} samples)\n"
            f"rpm: {file_rpm}"
            f"{'' if rpm == sig.rpm or rpm is None else f', using {rpm:g}'}\n"
            f"channels: {', '.join(sig.channels)}; units: "
            f"{', '.join(u or '?' for u in sig.units)}")

    def _fill_recent(self) -> None:
        self.recent_menu.clear()
        files = self.settings.recent_files()
        if not files:
            a = self.recent_menu.addAction("(no recent files)")
            a.setEnabled(False)
            return
        for p in files:
            a = self.recent_menu.addAction(p)
            a.triggered.connect(lambda *_, p=p: self._guarded(lambda: self.open_file(p)))
        self.recent_menu.addSeparator()
        clear = self.recent_menu.addAction("Clear list")
        clear.triggered.connect(lambda *_: (self.settings.clear_recent(), self._fill_recent()))

    def _fill_samples(self) -> None:
        self.samples_menu.clear()
        files = list_samples()
        if not files:
            a = self.samples_menu.addAction("(no sample signals found)")
            a.setEnabled(False)
            a.setToolTip("looked in: " + ", ".join(str(d) for d in sample_dirs())
                         + "; set BEARINGDX_SAMPLES to a folder of signals")
            return
        for p in files:
            a = self.samples_menu.addAction(p.name)
            a.setToolTip(str(p))
            a.triggered.connect(lambda *_, p=p: self._guarded(lambda: self.open_file(str(p))))

    def dragEnterEvent(self, ev: QtGui.QDragEnterEvent) -> None:
        if ev.mimeData().hasUrls():
            ev.acceptProposedAction()

    def dropEvent(self, ev: QtGui.QDropEvent) -> None:
        urls = [u.toLocalFile() for u in ev.mimeData().urls() if u.isLocalFile()]
        if not urls:
            return
        ev.acceptProposedAction()
        path = urls[0]
        if path.endswith(sessmod.SUFFIX):
            self._guarded(lambda: self.open_session(path))
        else:
            self.open_file(path)

    # parameters and processing ------------------------------------------------------------
    def _parameters_changed(self) -> None:
        try:
            p = self.params_panel.parameters()
            p.resolved_bearing()
        except BearingdxError as exc:
            self.error(str(exc))
            return
        self.session.parameters = p
        if self.signal is not None and not self._loading:
            self._show_meta()
            self._update_fault_lines()
            self._update_comparison()
            self.update_results()

    def _processing_changed(self) -> None:
        pp = self.processing_panel
        self.session.processing = Processing(band=pp.band(), cpw=pp.cpw.isChecked(),
                                             med=pp.med.isChecked())
        self.recompute_spectrum()

    def _tab_changed(self) -> None:
        if self._spectrum_dirty:
            self.recompute_spectrum()

    def ensure_spectrum(self) -> backend.Spectrum | None:
        """The measured SES, computed now if it is out of date."""
        if self._spectrum_dirty or (self.spectrum is None and self.signal is not None):
            self.recompute_spectrum(force=True)
        return self.spectrum

    def _update_fault_lines(self) -> None:
        rpm = self.rpm()
        if rpm is None:
            self.spectrum_view.set_fault_frequencies({})
            return
        ff = fault_frequencies(self.session.parameters.resolved_bearing(), rpm)
        self.spectrum_view.set_fault_frequencies(ff.to_dict())

    def processed(self) -> np.ndarray:
        sig = self._require_signal()
        return backend.preprocess(self.x, sig.fs, self.session.processing)

    def recompute_spectrum(self, force: bool = False) -> None:
        """Recompute the SES now if its views are visible (or ``force``), else on demand.

        Opening a 10 M-sample file must draw fast; the spectrum is computed when the envelope
        spectrum or results tab is shown, or when a result needs it.
        """
        if self.signal is None:
            return
        visible = self.tabs.currentWidget() in (self.spectrum_view, self.results_panel)
        if not (force or visible):
            self._spectrum_dirty = True
            return
        self._spectrum_dirty = False
        ok, why = backend.feature("ses")
        if not ok:
            self.spectrum = None
            self.spectrum_view.set_measured(None, None, why)
            self._update_comparison()
            return
        self.spectrum = backend.squared_envelope_spectrum(
            self.processed(), self.signal.fs, self.session.processing.band, self._ses_fmax())
        band = self.spectrum.band
        note = ("band " + (f"{band[0]:.0f}-{band[1]:.0f} Hz" if band else "(backend default)")
                + (", CPW" if self.session.processing.cpw else "")
                + (", MED" if self.session.processing.med else ""))
        unit = self.signal.units[max(self.channel.currentIndex(), 0)]
        self.spectrum_view.set_measured(self.spectrum.f, self.spectrum.s, note, unit)
        if self.ref_spectrum is not None:
            self.spectrum_view.set_reference(self.ref_spectrum.f, self.ref_spectrum.s)
        self._update_comparison()

    def _ses_fmax(self) -> float | None:
        """Highest cyclic frequency worth showing: 12 x the largest fault line (>= 500 Hz)."""
        rpm = self.rpm()
        if rpm is None:
            return None
        ff = fault_frequencies(self.session.parameters.resolved_bearing(), rpm)
        return max(500.0, 12.0 * max(ff.bpfi, ff.two_bsf, ff.bpfo))

    def compute_kurtogram(self) -> None:
        """Fast kurtogram of the (pre-processed) channel; its best band becomes the band."""
        sig = self._require_signal()
        QtWidgets.QApplication.setOverrideCursor(QtCore.Qt.CursorShape.WaitCursor)
        try:
            self.kurtogram = kg = backend.kurtogram(self.processed(), sig.fs)
        finally:
            QtWidgets.QApplication.restoreOverrideCursor()
        self.kurtogram_view.set_kurtogram(kg.kmap, sig.fs / 2, kg.levels)
        best = (float(kg.best.low), float(kg.best.high))
        row = int(np.argmin(np.abs(np.asarray(kg.levels) - kg.best.level)))
        self.kurtogram_view.show_band(best, row)
        self.kurtogram_view.label.setText(
            f"maximum kurtosis {kg.best.value:.3g} at level {kg.best.level:.2f}: band "
            f"{best[0]:.0f}-{best[1]:.0f} Hz (used); click any cell to use its band instead")
        self.tabs.setCurrentWidget(self.kurtogram_view)
        self.processing_panel.set_band(best, emit=True)

    def _kurtogram_clicked(self, row: int, col: int) -> None:
        if self.kurtogram is None:
            return
        band = backend.kurtogram_band_at(self.kurtogram, row, col)
        self.kurtogram_view.show_band(band, row)
        self.kurtogram_view.label.setText(
            f"band {band[0]:.0f}-{band[1]:.0f} Hz (level {self.kurtogram.levels[row]:.2f}); "
            "envelope spectrum updated")
        self.processing_panel.set_band(band, emit=True)

    # picking ------------------------------------------------------------------------------
    def _apply_picks(self, picks: list[tuple[float, float]]) -> None:
        self.session.picks = sorted((float(a), float(c)) for a, c in picks)
        self.time_view.set_picks(self.session.picks)
        sel = self.time_view.selected
        self.picking_panel.set_picks(self.session.picks, sel)
        self.update_results()

    def set_picks(self, picks: list[tuple[float, float]], text: str = "set passes") -> None:
        """Replace the picks as one undoable step."""
        old = list(self.session.picks)
        new = sorted((float(a), float(c)) for a, c in picks)
        if new != old:
            self.undo_stack.push(PicksCommand(self, old, new, text))

    def detect(self) -> None:
        sig = self._require_signal()
        rpm = self._require_rpm()
        info = self.picking_panel.current()
        if info is None:
            raise BearingdxError("no detector is available")
        values = self.picking_panel.values()
        band = self.session.processing.band
        ctx = backend.fault_context(self.session.parameters, rpm, band)
        QtWidgets.QApplication.setOverrideCursor(QtCore.Qt.CursorShape.WaitCursor)
        try:
            out = backend.run_detector(info, self.x, sig.fs, ctx, values)
        finally:
            QtWidgets.QApplication.restoreOverrideCursor()
        picks = out.picks
        if sig.start_time:
            picks = [(a + sig.start_time, c + sig.start_time) for a, c in picks]
        self.session.pass_period_s = out.period_s
        self.session.detected_picks = sorted((float(a), float(c)) for a, c in picks)
        self.session.detector_dt_s = out.dt_best if math.isfinite(out.dt_best) else None
        self.session.detector_dt_stderr_s = (out.dt_stderr if math.isfinite(out.dt_stderr)
                                             else None)
        self.session.detector_dt_std_s = out.dt_std if math.isfinite(out.dt_std) else None
        self.session.detector_dt_systematic_s = (
            out.dt_systematic if math.isfinite(out.dt_systematic) else None)
        self.session.detector_dt_resolution_s = (
            out.dt_resolution if math.isfinite(out.dt_resolution) else None)
        self.detector_warnings = [f"detector {info.name}: {w}" for w in out.warnings]
        self.session.detector = info.name
        self.session.detector_params = values
        if not picks:
            self.info(f"{info.name}: no passes detected")
        before = list(self.session.picks)
        self.set_picks(picks, f"detect ({info.name})")
        if self.session.picks == before:  # no undo step: the results follow this detection
            self.update_results()
        self.info(f"{info.name}: {len(picks)} passes")
        if picks:
            a, c = picks[0]
            period = (picks[1][0] - a) if len(picks) > 1 else 10 * (c - a)
            self.time_view.zoom_to(a - 0.25 * period, a + 1.25 * period)

    def _marker_moving(self, index: int, which: str, t: float) -> None:
        if index >= len(self.session.picks):
            return
        picks = list(self.session.picks)
        a, c = picks[index]
        picks[index] = (t, c) if which == "A" else (a, t)
        self._show_sizing(picks)

    def _marker_moved(self, index: int, which: str, t: float) -> None:
        if index >= len(self.session.picks):
            return
        picks = list(self.session.picks)
        a, c = picks[index]
        picks[index] = (t, c) if which == "A" else (a, t)
        self.time_view.selected = index
        self.set_picks(picks, f"move {which} of pass {index + 1}")

    def _select_pass(self, index: int) -> None:
        self.time_view.select(index)
        self.picking_panel.set_picks(self.session.picks, index)

    def _default_interval(self) -> float:
        dts = self.session.intervals()
        if dts.size:
            return float(np.median(dts))
        rpm = self.rpm()
        if rpm is not None:  # a 1 mm trailing-edge spall at this speed
            from ..kinematics import cage_angular_speed
            b = self.session.parameters.resolved_bearing()
            return 2 * math.asin(1e-3 / (2 * b.outer_race_radius)) / cage_angular_speed(b, rpm)
        return 1e-3

    def _plot_clicked(self, t: float) -> None:
        mods = QtWidgets.QApplication.keyboardModifiers()
        if not (self.act_add_mode.isChecked()
                or mods & QtCore.Qt.KeyboardModifier.ControlModifier):
            return
        self.add_pass(t)

    def add_pass(self, t_entry: float, t_exit: float | None = None) -> None:
        """Add one pass (A at ``t_entry``; C one typical interval later unless given)."""
        self._require_signal()
        c = t_entry + self._default_interval() if t_exit is None else t_exit
        picks = list(self.session.picks) + [(t_entry, c)]
        self.set_picks(picks, "add pass")
        new = sorted(picks).index((float(t_entry), float(c)))
        self._select_pass(new)

    def selected_pass(self) -> int | None:
        r = self.picking_panel.selected_row()
        return r if r is not None else self.time_view.selected

    def delete_selected(self) -> None:
        i = self.selected_pass()
        if i is None or i >= len(self.session.picks):
            raise BearingdxError("select a pass first (click a marker or a table row)")
        picks = list(self.session.picks)
        del picks[i]
        self.time_view.selected = None
        self.set_picks(picks, f"delete pass {i + 1}")

    def clear_picks(self) -> None:
        self.set_picks([], "clear passes")

    def _snapped(self, a: float, c: float) -> tuple[float, float]:
        sig = self._require_signal()
        win = max(0.25 * (c - a), 2.0 / sig.fs)
        return (backend.snap_time(self.x, sig.fs, a, "onset", win, sig.start_time),
                backend.snap_time(self.x, sig.fs, c, "extremum", win, sig.start_time))

    def snap_selected(self) -> None:
        i = self.selected_pass()
        if i is None or i >= len(self.session.picks):
            raise BearingdxError("select a pass first (click a marker or a table row)")
        picks = list(self.session.picks)
        picks[i] = self._snapped(*picks[i])
        self.set_picks(picks, f"snap pass {i + 1}")

    def snap_all(self) -> None:
        self.set_picks([self._snapped(a, c) for a, c in self.session.picks], "snap all")

    # results ------------------------------------------------------------------------------
    def _show_sizing(self, picks: list[tuple[float, float]]) -> dict[str, Any] | None:
        """Compute the size for ``picks`` and show it; returns the result (None if none)."""
        result, err = None, None
        ss = self.session
        # a detector that resolved no entry leaves no picks: its bound is still the result
        refused = (not picks and not ss.detected_picks
                   and ss.detector_dt_resolution_s is not None)
        if (picks or refused) and self.signal is not None:
            ok, why = backend.feature("sizing")
            rpm = self.rpm()
            if not ok:
                err = why
            elif rpm is None:
                err = "enter the shaft speed to size the spall"
            else:
                try:
                    t0 = self.signal.start_time
                    bpfo = (1.0 / self.session.pass_period_s if self.session.pass_period_s
                            else None)
                    if picks == ss.detected_picks and (ss.detector_dt_s is not None
                                                       or refused):
                        result = backend.size_from_estimate(
                            math.nan if ss.detector_dt_s is None else ss.detector_dt_s,
                            ss.detector_dt_stderr_s, ss.detector_dt_std_s,
                            picks, ss.parameters, self.signal.fs, rpm, bpfo,
                            ss.detector_dt_systematic_s, ss.detector_dt_resolution_s)
                    else:
                        result = backend.size_from_picks(
                            [(a - t0, c - t0) for a, c in picks], ss.parameters,
                            self.signal.fs, rpm, x=self.x, measured_bpfo_hz=bpfo)
                except BearingdxError as exc:
                    err = str(exc)
        self.results_panel.set_sizing(result, err)
        if result is not None:
            self.live_result.setText(spall_verdict(result)
                                     + f"\ninterval: {result.get('interval_source', '')}")
        else:
            dts = np.asarray([c - a for a, c in picks]) if picks else np.empty(0)
            self.live_result.setText(
                (f"median dt = {np.median(dts) * 1e3:.4f} ms over {dts.size} passes\n"
                 if dts.size else "") + (err or ""))
        return result

    def update_results(self) -> None:
        self.sizing = self._show_sizing(self.session.picks)
        self.warnings = list(self.detector_warnings) + list(self.reference_warnings)
        self.warnings += list(self.sizing.get("warnings", [])) if self.sizing else []
        if self.signal is not None and self.rpm() is None:
            self.warnings.append("shaft speed unknown: enter it in the Parameters panel")
        self.results_panel.set_warnings(self.warnings)
        self._update_curve()
        if self.calibrated is not None:
            self._show_calibrated()
        self.session.results = {"sizing": self.sizing, "warnings": self.warnings,
                                "comparison": self._comparison_rows(),
                                "calibrated": (self.calibrated or {}).get("spall")}
        self.resultChanged.emit(self.sizing)

    def _update_curve(self) -> None:
        rpm = self.rpm()
        if rpm is None:
            return
        lengths = np.linspace(0.1e-3, 6e-3, 120)
        curves = backend.geometric_curve(self.session.parameters, rpm, lengths)
        self.curve_view.set_curves(lengths * 1e3, {k: v * 1e3 for k, v in curves.items()})
        if self.sizing is not None and self.sizing.get("dt_s") is not None:
            self.curve_view.set_measurement(self.sizing["dt_s"] * 1e3,
                                            self.sizing.get("length_mm"))
        elif self.session.picks:
            self.curve_view.set_measurement(float(np.median(self.session.intervals())) * 1e3,
                                            None)
        else:
            self.curve_view.set_measurement(None, None)

    def _comparison_rows(self) -> list[dict[str, Any]]:
        rpm = self.rpm()
        if rpm is None:
            return []
        ff = fault_frequencies(self.session.parameters.resolved_bearing(), rpm)
        return backend.comparison_table(ff.to_dict(), self.spectrum, self.ref_spectrum)

    def _update_comparison(self) -> None:
        self.results_panel.set_comparison(self._comparison_rows())

    # physics jobs -------------------------------------------------------------------------
    def start_job(self, name: str, fn: Callable[..., Any], on_done: Callable[[Any], None]
                  ) -> Job:
        """Run ``fn(progress, cancel)`` in a worker thread with the progress bar and Cancel."""
        if self.job is not None:
            raise BearingdxError(f"{self.job.name} is still running: wait or cancel it")
        job = Job(name, fn, self)
        self.job = job
        self.progress.setValue(0)
        self.progress.show()
        self.progress_label.setText(name)
        self.cancel_button.show()
        self.act_cancel.setEnabled(True)
        for a in (self.act_simulate, self.act_tehl):
            a.setEnabled(False)

        def progress(frac: float, msg: str) -> None:
            self.progress.setValue(int(round(frac * 1000)))
            self.progress_label.setText(f"{name}: {msg}" if msg else name)

        def finished(result: Any) -> None:
            self._guarded(lambda: on_done(result))
            self.info(f"{name}: done")

        job.progress.connect(progress)
        job.finished.connect(finished)
        job.failed.connect(lambda msg: self.error(msg, title=f"{name} failed"))
        job.cancelled.connect(lambda: self.info(f"{name}: cancelled"))
        job.done.connect(self._job_done)
        job.start()
        return job

    def _job_done(self) -> None:
        job = self.job
        self.job = None
        if job is not None:
            job.wait(5000)
            job.deleteLater()
        self.progress.hide()
        self.cancel_button.hide()
        self.progress_label.setText("")
        self.act_cancel.setEnabled(False)
        self._refresh_features(detectors=False)

    def cancel_job(self) -> None:
        if self.job is not None:
            self.job.cancel()
            self.progress_label.setText(f"{self.job.name}: cancelling...")

    def simulate_reference(self, duration: float | None = None) -> Job:
        sig = self._require_signal()
        rpm = self._require_rpm()
        params = self.session.parameters
        length = (self.sizing or {}).get("length_mm")
        length_m = None if length is None else length * 1e-3
        dur = float(duration) if duration is not None else min(sig.duration, 2.0)

        def work(progress, cancel):
            return backend.simulate_reference(params, rpm, sig.fs, dur, length_m,
                                              progress=progress, cancel=cancel)

        def done(result) -> None:
            ref, info = result
            self.reference = ref
            self.reference_warnings = [f"reference simulation ({info.get('defect')}): {w}"
                                       for w in info.get("warnings", [])]
            if backend.feature("ses")[0]:
                spec = self.ensure_spectrum()
                band = spec.band if spec else self.session.processing.band
                self.ref_spectrum = backend.squared_envelope_spectrum(ref.channel(0), ref.fs,
                                                                      band)
                self.spectrum_view.set_reference(self.ref_spectrum.f, self.ref_spectrum.s)
            self._update_comparison()
            self.update_results()

        return self.start_job("Simulate reference", work, done)

    def tehl_contact(self, race: str = "outer") -> Job:
        rpm = self._require_rpm()
        params = self.session.parameters

        def work(progress, cancel):
            return backend.solve_tehl(params, rpm, race, progress=progress, cancel=cancel)

        def done(fields: backend.TEHLFields) -> None:
            self.tehl = fields
            self.tehl_view.set_fields(fields.x, fields.y,
                                      {"p": fields.p, "h": fields.h, "T": fields.T},
                                      tehl_summary(fields.summary))
            self.tabs.setCurrentWidget(self.tehl_view)
            self.session.results["tehl"] = fields.summary

        return self.start_job("TEHL contact", work, done)

    # sessions -----------------------------------------------------------------------------
    def save_session_dialog(self) -> None:
        start = self.settings.get_str("paths/last_session_dir", str(Path.home()))
        path, _ = QtWidgets.QFileDialog.getSaveFileName(self, "Save session", start,
                                                        SESSION_FILTER)
        if path:
            if not path.endswith((".h5", ".hdf5")):
                path += sessmod.SUFFIX
            self.save_session(path)

    def save_session(self, path: str | os.PathLike[str]) -> Path:
        """Save the session (file reference, parameters, picks, results) atomically."""
        self.ensure_spectrum()
        self.update_results()
        out = sessmod.save_session(self.session, path)
        self.undo_stack.setClean()
        self.settings.set("paths/last_session_dir", str(Path(path).parent))
        self.info(f"session saved to {out}")
        return out

    def open_session_dialog(self) -> None:
        start = self.settings.get_str("paths/last_session_dir", str(Path.home()))
        path, _ = QtWidgets.QFileDialog.getOpenFileName(self, "Open session", start,
                                                        SESSION_FILTER)
        if path:
            self.open_session(path)

    def open_session(self, path: str | os.PathLike[str]) -> bool:
        """Restore a saved session: re-reads its signal file, parameters, picks."""
        s = sessmod.load_session(path)
        return self.restore(s)

    def restore(self, s: Session) -> bool:
        if s.source is None:
            raise BearingdxError("the session names no signal file")
        if not Path(s.source).exists():
            raise BearingdxError(f"the session's signal file {s.source} no longer exists. "
                                 "Fix: move it back, then open the session again")
        sig = backend.load_signal(s.source, fs=s.fs_override)
        self.session = Session(source=s.source, channel=s.channel, fs_override=s.fs_override,
                               parameters=s.parameters, processing=s.processing,
                               detector=s.detector, detector_params=dict(s.detector_params),
                               picks=list(s.picks), pass_period_s=s.pass_period_s,
                               detected_picks=list(s.detected_picks),
                               detector_dt_s=s.detector_dt_s,
                               detector_dt_stderr_s=s.detector_dt_stderr_s,
                               detector_dt_std_s=s.detector_dt_std_s,
                               detector_dt_systematic_s=s.detector_dt_systematic_s,
                               detector_dt_resolution_s=s.detector_dt_resolution_s,
                               results={})
        self.undo_stack.clear()
        self.reference = self.ref_spectrum = None
        self.calibrated = None
        self.params_panel.set_parameters(s.parameters)
        self.processing_panel.blockSignals(True)
        self.processing_panel.set_band(s.processing.band)
        self.processing_panel.cpw.setChecked(s.processing.cpw)
        self.processing_panel.med.setChecked(s.processing.med)
        self.processing_panel.blockSignals(False)
        if s.detector and self.picking_panel.select_detector(s.detector):
            self.picking_panel.set_values(s.detector_params)
        self.set_signal(sig, s.source, channel=s.channel, keep_session=True)
        self.picking_panel.set_picks(self.session.picks, None)
        self.settings.add_recent(str(Path(s.source).resolve()))
        self._fill_recent()
        return True

    def autosave(self) -> Path | None:
        if self.session.source is None:
            return None
        try:
            return sessmod.write_autosave(self.session)
        except (BearingdxError, OSError) as exc:
            self.info(f"autosave failed: {exc}")
            return None

    def offer_recovery(self, ask: bool = True) -> bool:
        """If an autosave is left over from a crash, offer to restore it."""
        path = sessmod.find_recovery()
        if path is None:
            return False
        try:
            s = sessmod.load_session(path)
        except BearingdxError:
            sessmod.clear_autosave(path)
            return False
        if ask:
            answer = QtWidgets.QMessageBox.question(
                self, "Recover session",
                f"bearingdx did not close cleanly last time. Restore the autosaved session "
                f"({s.source}, {len(s.picks)} passes)?")
            if answer != QtWidgets.QMessageBox.StandardButton.Yes:
                sessmod.clear_autosave(path)
                return False
        ok = bool(self._guarded(lambda: self.restore(s)))
        if ok:   # now this process's session: autosaved under its own name from here on
            sessmod.clear_autosave(path)
            self.autosave()
        return ok

    # exports ------------------------------------------------------------------------------
    def result_dict(self) -> dict[str, Any]:
        """The session and results as strict-JSON data (the GUI's JSON export)."""
        d = self.session.to_dict()
        rpm = self.rpm()
        if self.signal is not None:
            d["file_info"] = backend.signal_info(self.signal)
        if rpm is not None:
            d["fault_frequencies_hz"] = fault_frequencies(
                self.session.parameters.resolved_bearing(), rpm).to_dict()
        return d

    def _save_dialog(self, title: str, filt: str, suffix: str) -> str | None:
        start = self.settings.get_str("paths/last_export_dir", str(Path.home()))
        path, _ = QtWidgets.QFileDialog.getSaveFileName(self, title, start, filt)
        if not path:
            return None
        if not path.lower().endswith(suffix):
            path += suffix
        self.settings.set("paths/last_export_dir", str(Path(path).parent))
        return path

    def export_json_dialog(self) -> None:
        path = self._save_dialog("Export JSON", "JSON (*.json)", ".json")
        if path:
            self.export_json(path)

    def export_json(self, path: str | os.PathLike[str]) -> Path:
        from ..atomic import atomic_write_text
        from ..cli.output import to_json

        self.ensure_spectrum()
        self.update_results()
        data = self.result_dict()
        ok, _ = backend.feature("analysis")
        atomic_write_text(path, to_json(data) + "\n")
        self.info(f"JSON written to {path}" + ("" if ok else " (session and GUI results)"))
        return Path(path)

    def analysis_job(self, name: str, then: Callable[[Any], None], **extra: Any) -> Job:
        """Run :func:`bearingdx.analysis.analyze` on the session in a worker thread: the
        current picks enter it through the ``manual`` detector (the same pipeline as any
        detector), else the session's detector runs."""
        sig = self._require_signal()
        rpm = self._require_rpm()
        if self.session.source is None:
            raise BearingdxError("exports need a signal file (this signal is only in memory)")
        p = self.session.parameters
        t0 = sig.start_time
        if self.session.picks and not self.session.picks_are_detected:
            detector = "manual"   # hand-edited picks enter the pipeline as detections
            dparams: dict[str, Any] = {
                "t_entry": tuple(a - t0 for a, _ in self.session.picks),
                "t_exit": tuple(c - t0 for _, c in self.session.picks)}
        else:
            detector = self.session.detector or "robust"
            dparams = {k: v for k, v in self.session.detector_params.items() if v is not None}
        kwargs = dict(channel=self.session.channel, bearing=p.resolved_bearing(), rpm=rpm,
                      fs=self.session.fs_override, load_n=p.load_n, detector=detector,
                      detector_params=dparams,
                      spall_depth_mm=None if p.spall_depth_m is None else p.spall_depth_m * 1e3,
                      calibration_replicates=p.calibration_replicates,
                      calibration_seed=p.calibration_seed, size_any_fault=True)
        kwargs.update(extra)
        source = self.session.source

        def work(progress, cancel):
            return backend._call("analysis", source, progress=progress, cancel=cancel,
                                 **kwargs)

        return self.start_job(name, work, then)

    def calibrate(self) -> Job:
        """Model-calibrated sizing of the current picks (bearingdx.analysis with
        ``calibrate=True``: simulations over candidate sizes, the same detector on each, the
        Delta-t(L) curve inverted); shown beside the geometric size, with its curve."""
        if not self.session.picks:
            raise BearingdxError("no A/C picks to calibrate: run a detector or add passes")
        picks = list(self.session.picks)

        def then(result: Any) -> None:
            sp = result.spall.to_dict() if result.spall is not None else None
            opts = result.options
            self.calibrated = {"spall": sp, "picks": picks,
                               "runs": opts.get("calibration_replicates"),
                               "seed": opts.get("calibration_seed")}
            self.session.results["calibrated"] = sp
            self._show_calibrated()

        return self.analysis_job("Model calibration", then, calibrate=True, compare=False)

    def _show_calibrated(self) -> None:
        cal = self.calibrated
        if not cal or not cal.get("spall"):
            self.results_panel.calibrated.setText("")
            self.curve_view.set_curves(np.empty(0), {"calibrated": np.empty(0)})
            return
        sp = cal["spall"]
        stale = cal["picks"] != self.session.picks
        curve = sp.get("calibration") or {}
        if curve.get("lengths_mm"):
            dt = np.array([np.nan if v is None else v for v in curve["dt_s"]], float)
            self.curve_view.set_curves(np.asarray(curve["lengths_mm"], float),
                                       {"calibrated": dt * 1e3})
        L, u = sp.get("length_mm"), sp.get("uncertainty_mm")
        text = (f"{sp.get('method')}: L = {L:.3f} +- {u:.3f} mm" if L is not None and u
                is not None else f"{sp.get('method')}: no size ({'; '.join(sp.get('notes', []))})")
        if cal.get("runs") is not None:
            text += f" ({cal['runs']} simulated runs / size, seed {cal['seed']})"
        if stale:
            text += " (picks changed since: run Analysis > Model-calibrated size again)"
        self.results_panel.calibrated.setText(text)

    def export_html_dialog(self) -> None:
        path = self._save_dialog("Export HTML report", "HTML (*.html)", ".html")
        if path:
            self.export_html(path)

    def export_html(self, path: str | os.PathLike[str]) -> Job:
        """Write the self-contained HTML report (bearingdx.report) from a worker thread."""
        def then(result: Any) -> None:
            backend._call("report", result, path)
            self.info(f"report written to {path}")
        return self.analysis_job("HTML report", then)

    def export_rrd_dialog(self) -> None:
        path = self._save_dialog("Export Rerun recording", "Rerun (*.rrd)", ".rrd")
        if path:
            self.export_rrd(path)

    def export_rrd(self, path: str | os.PathLike[str]) -> Job:
        """Write the Rerun recording (.rrd) of the analysis from a worker thread."""
        def then(result: Any) -> None:
            backend._call("rerun", result, path)
            self.info(f"recording written to {path}")
        return self.analysis_job("Rerun export", then)

    def export_png_dialog(self) -> None:
        path = self._save_dialog("Export PNG", "PNG (*.png)", ".png")
        if path:
            self.export_png(path)

    def export_png(self, path: str | os.PathLike[str], widget: QtWidgets.QWidget | None = None
                   ) -> Path:
        """PNG of the current view (pyqtgraph's ImageExporter for plots, else a grab)."""
        import pyqtgraph as pg
        import pyqtgraph.exporters as pgex

        from ..atomic import atomic_path

        widget = widget or self.tabs.currentWidget()
        plots = widget.findChildren(pg.PlotWidget) if not isinstance(
            widget, pg.PlotWidget) else [widget]
        with atomic_path(path, suffix=".png") as tmp:
            if len(plots) == 1 and not widget.findChildren(pg.GraphicsLayoutWidget):
                exporter = pgex.ImageExporter(plots[0].plotItem)
                exporter.parameters()["width"] = max(int(plots[0].width()), 400)
                exporter.export(str(tmp))
            elif not widget.grab().save(str(tmp), "PNG"):
                raise BearingdxError(f"could not write {path}")
        self.info(f"PNG written to {path}")
        return Path(path)

    # misc ---------------------------------------------------------------------------------
    def view_all(self) -> None:
        w = self.tabs.currentWidget()
        if hasattr(w, "view_all"):
            w.view_all()
        else:
            self.time_view.view_all()

    def about(self) -> None:
        from .. import __version__
        QtWidgets.QMessageBox.about(
            self, "About bearingdx",
            f"bearingdx {__version__}\nOuter-ring spall sizing from the double impact, with "
            "a TEHL + 5-DOF physics backend.")

    def _restore_settings(self) -> None:
        geo = self.settings.get_bytes("window/geometry")
        if geo is not None:
            self.restoreGeometry(geo)
        else:
            self.resize(1400, 860)
        state = self.settings.get_bytes("window/state")
        if state is not None:
            self.restoreState(state)
        load = self.settings.get_float("parameters/load_n")
        bearing = self.settings.get_str("parameters/bearing", "")
        try:
            p = Parameters(bearing=bearing or "paper-6205",
                           load_n=load if load is not None else 500.0)
            p.resolved_bearing()
        except BearingdxError:
            p = Parameters()
        self.session.parameters = p
        self.params_panel.set_parameters(p)

    def closeEvent(self, ev: QtGui.QCloseEvent) -> None:
        if self.job is not None:
            self.job.cancel()
            self.job.wait(10000)
        self.settings.set("window/geometry", self.saveGeometry())
        self.settings.set("window/state", self.saveState())
        self.settings.set("parameters/bearing", self.session.parameters.bearing)
        self.settings.set("parameters/load_n", self.session.parameters.load_n)
        self.autosave_timer.stop()
        sessmod.clear_autosave()   # a clean exit leaves nothing to recover
        super().closeEvent(ev)
        if self._gc.timer.isActive():
            self._gc.timer.stop()
            MainWindow._open_windows -= 1
            gc.collect()
            if MainWindow._open_windows == 0:
                gc.enable()

"""``thesislib.plotting.live_sliders``: nothing drawn until a control is used (a notebook executed without a
browser can otherwise hang on ``ipywidgets.interactive``'s first drawing), then every change redraws."""

from __future__ import annotations

import ipywidgets as widgets

from thesislib.plotting import live_sliders


def test_live_sliders_draw_only_when_used_then_on_every_change():
    calls = []
    box = live_sliders(lambda x, k: calls.append((x, k)), x=widgets.IntSlider(value=3, min=0, max=9),
                       k=widgets.fixed(7))
    assert calls == []  # displayed or not, nothing drawn while the notebook is executed
    box.manual_button.click()
    assert calls == [(3, 7)]
    box.kwargs_widgets[0].value = 5
    assert calls == [(3, 7), (5, 7)]


def test_plain_interactive_draws_at_once():
    """What live_sliders avoids (if ipywidgets stops drawing at once, live_sliders may go)."""
    calls = []
    widgets.interactive(lambda x: calls.append(x), x=widgets.IntSlider(value=3))
    assert calls == [3]

"""The plan's layer styles as QGIS reads them from a GeoPackage's ``layer_styles`` table: a
QML document a layer, written without QGIS (plain XML), so that the command line's
GeoPackage opens in QGIS drawn as the plugin draws its layers: footprints as translucent
outlines under everything else, the area's outline bold, stations as small yellow points,
flight lines red, no-fly zones hatched, the promise's gaps filled red, ground control points
as red crosses and checkpoints blue.

The table is the one QGIS itself creates (``f_table_name``, ``styleName``, ``styleQML``,
``useAsDefault`` …); QGIS loads a layer's default style from it when the layer is opened.
Symbols are written with ``<prop k= v=>`` pairs, which every QGIS 3 reads.
"""

from __future__ import annotations

from collections.abc import Iterable
from xml.sax.saxutils import quoteattr

#: The QGIS version the documents declare (the oldest the project supports).
QGIS_VERSION = "3.22.0-Białowieża"


def _props(props: dict[str, str]) -> str:
    return "".join(f"<prop k={quoteattr(k)} v={quoteattr(v)}/>" for k, v in props.items())


def _layer(cls: str, props: dict[str, str], sub: str = "") -> str:
    return f'<layer class="{cls}" enabled="1" locked="0" pass="0">{_props(props)}{sub}</layer>'


def _symbol(kind: str, name: str, layers: str) -> str:
    return f'<symbol type="{kind}" name="{name}" alpha="1" clip_to_extent="1" force_rhr="0">{layers}</symbol>'


def _fill(color: str, outline: str, width: str) -> str:
    return _layer(
        "SimpleFill",
        {
            "color": color,
            "style": "solid" if not color.endswith(",0") else "no",
            "outline_color": outline,
            "outline_style": "solid",
            "outline_width": width,
            "outline_width_unit": "MM",
            "joinstyle": "miter",
        },
    )


def _marker(name: str, color: str, outline: str, size: str) -> str:
    return _layer(
        "SimpleMarker",
        {
            "name": name,
            "color": color,
            "outline_color": outline,
            "outline_width": "0.2",
            "size": size,
            "size_unit": "MM",
            "outline_style": "solid",
        },
    )


def _line(color: str, width: str) -> str:
    return _layer(
        "SimpleLine",
        {"line_color": color, "line_width": width, "line_width_unit": "MM", "line_style": "solid", "capstyle": "round"},
    )


def _hatch(color: str) -> str:
    sub = _symbol("line", "@0@1", _line(color, "0.3"))
    return _layer("LinePatternFill", {"angle": "45", "distance": "2", "distance_unit": "MM", "color": color}, sub)


def _single(symbol: str) -> str:
    head = '<renderer-v2 type="singleSymbol" symbollevels="0" enableorderby="0" forceraster="0">'
    return f"{head}<symbols>{symbol}</symbols></renderer-v2>"


def _by_role(control: str, check: str) -> str:
    cats = (
        '<categories><category render="true" symbol="0" value="control" label="control point"/>'
        '<category render="true" symbol="1" value="check" label="checkpoint"/></categories>'
    )
    return (
        '<renderer-v2 type="categorizedSymbol" attr="role" symbollevels="0" enableorderby="0" forceraster="0">'
        f"{cats}<symbols>{control}{check}</symbols></renderer-v2>"
    )


def _document(renderer: str, labels: str = "") -> str:
    return (
        "<!DOCTYPE qgis PUBLIC 'http://mrcc.com/qgis.dtd' 'SYSTEM'>"
        f'<qgis version="{QGIS_VERSION}" styleCategories="Symbology|Labeling">{renderer}{labels}</qgis>'
    )


def _labels(field: str, max_scale_denominator: int) -> str:
    """Labels of ``field``, shown from 1:``max_scale_denominator`` on (closer in)."""
    return (
        '<labeling type="simple"><settings calloutType="simple">'
        f'<text-style fieldName="{field}" fontSize="6" textColor="33,33,33,255" isExpression="0"/>'
        f'<rendering scaleVisibility="1" scaleMin="0" scaleMax="{max_scale_denominator}"/>'
        "</settings></labeling>"
    )


def _filled(color: str, outline: str, width: str, extra: str = "") -> str:
    """A polygon layer's QML: one fill symbol (and ``extra`` symbol layers above it)."""
    return _document(_single(_symbol("fill", "0", _fill(color, outline, width) + extra)))


def _styles() -> dict[str, tuple[str, str]]:
    """Layer name -> (style name, QML)."""
    outlines = _filled("0,0,0,0", "46,125,50,140", "0.2")  # the footprints: outlines that hide nothing
    gaps = _filled("214,39,40,150", "120,20,20,255", "0.4")
    return {
        "footprints": ("flightplan footprints", outlines),
        "survey_area": ("flightplan survey area", _filled("0,0,0,0", "21,101,192,255", "0.7")),
        "camera_stations": (
            "flightplan camera stations",
            _document(
                _single(_symbol("marker", "0", _marker("circle", "255,235,59,255", "33,33,33,255", "1.6"))),
                _labels("seq", 2500),
            ),
        ),
        "flight_lines": (
            "flightplan flight lines",
            _document(_single(_symbol("line", "0", _line("211,47,47,255", "0.5")))),
        ),
        "no_fly": ("flightplan no-fly zones", _filled("0,0,0,0", "198,40,40,255", "0.5", _hatch("198,40,40,255"))),
        "promise_gaps": ("flightplan promise gaps", gaps),
        "gcps": (
            "flightplan ground control",
            _document(
                _by_role(
                    _symbol("marker", "0", _marker("cross_fill", "214,39,40,255", "255,255,255,255", "4")),
                    _symbol("marker", "1", _marker("cross_fill", "31,78,156,255", "255,255,255,255", "4")),
                ),
                _labels("id", 10000),
            ),
        ),
        "photo_footprints": ("flightplan photo footprints as flown", outlines),
        "gaps": ("flightplan gaps", gaps),
    }


STYLES = _styles()


def style_rows(layer_names: Iterable[str], date: str) -> dict[str, list[str] | list[bool]] | None:
    """The ``layer_styles`` table's columns for the styled layers among ``layer_names`` (None
    when there is none), each its layer's default style, dated ``date``."""
    names = [n for n in layer_names if n in STYLES]
    if not names:
        return None
    return {
        "f_table_catalog": [""] * len(names),
        "f_table_schema": [""] * len(names),
        "f_table_name": names,
        "f_geometry_column": ["geom"] * len(names),
        "styleName": [STYLES[n][0] for n in names],
        "styleQML": [STYLES[n][1] for n in names],
        "styleSLD": [""] * len(names),
        "useAsDefault": [True] * len(names),
        "description": [f"the {n} layer as flightplan_gis draws it" for n in names],
        "owner": [""] * len(names),
        "ui": [""] * len(names),
        "update_time": [date] * len(names),
    }

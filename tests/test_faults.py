"""A photo's faults and a gap's causes as sets of flags, written in the words the outputs
have always used."""

import shapely

from flightplan_gis.check.faults import MISSING, Fault, Gap


def test_a_set_of_faults_reads_in_one_order():
    both = Fault.BLURRED | Fault.TOO_HIGH
    assert both.words == ("too_high", "blurred")
    assert str(both) == "too_high, blurred"
    assert str(Fault(0)) == "" and not Fault(0)
    assert Fault.TILTED in Fault.TILTED | Fault.BLURRED and Fault.TOO_HIGH not in Fault.TILTED


def test_a_gap_without_faults_is_put_down_to_missing_photos():
    square = shapely.box(0, 0, 10, 10)
    missing, tilted_blurred = Gap(square, Fault(0)), Gap(square, Fault.TILTED | Fault.BLURRED)
    assert missing.cause == MISSING and tilted_blurred.cause == "tilted, blurred"
    assert missing.put_down_to(Fault(0)) and not missing.put_down_to(Fault.TILTED)
    assert tilted_blurred.put_down_to(Fault.BLURRED) and not tilted_blurred.put_down_to(Fault(0))
    assert missing.area_m2 == 100.0

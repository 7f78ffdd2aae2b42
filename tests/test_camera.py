import pytest

from flightplan_gis.camera import CameraDatabase, load_camera_file
from flightplan_gis.errors import CameraError


def test_thesis_cameras_as_appendix_b(db):
    d800 = db.get("Nikon D800")
    assert (d800.sensor_width_mm, d800.sensor_height_mm, d800.image_width_px, d800.image_height_px) == (
        35.9,
        24,
        7360,
        4912,
    )
    c6d = db.get("canon eos 6d")
    assert (c6d.sensor_width_mm, c6d.image_width_px, c6d.image_height_px) == (36, 5472, 3648)
    a99 = db.get("Sony SLT-A99")
    assert (a99.sensor_width_mm, a99.image_width_px, a99.image_height_px) == (35.9, 6000, 4000)
    assert len(db) >= 13


def test_derived_crop_factor(db):
    assert db.get("Canon EOS 6D").crop_factor == pytest.approx(1.0)
    p4 = db.get("DJI Phantom 4 Pro")
    assert p4.crop_factor == pytest.approx(2.73, abs=0.01)
    assert p4.equivalent_focal_mm(8.8) == pytest.approx(24, abs=0.1)


def test_every_entry_has_a_source(db):
    assert all(c.source.strip() for c in db)


def test_unknown_camera_suggests(db):
    with pytest.raises(CameraError, match="Phantom 4 Pro"):
        db.get("phantom 4 pr")


def test_user_file_adds_and_bad_entry_names_file_entry_field(tmp_path):
    good = tmp_path / "mine.toml"
    good.write_text(
        '[[camera]]\nname = "My Cam"\nsensor_width_mm = 23.5\nsensor_height_mm = 15.6\n'
        'image_width_px = 6000\nimage_height_px = 4000\nfocal_mm = [20]\nsource = "mine"\n'
    )
    db = CameraDatabase.load([good], use_user_file=False)
    assert db.get("my cam").focal_mm == (20.0,)
    bad = tmp_path / "bad.toml"
    bad.write_text('[[camera]]\nname = "Broken"\nsensor_width_mm = 23.5\n')
    with pytest.raises(CameraError) as e:
        load_camera_file(bad)
    msg = str(e.value)
    assert str(bad) in msg and "Broken" in msg and "sensor_height_mm" in msg


def test_per_user_default_file(tmp_path, monkeypatch):
    cfg = tmp_path / "cfg" / "flightplan_gis"
    cfg.mkdir(parents=True)
    (cfg / "cameras.toml").write_text(
        '[[camera]]\nname = "Field Cam"\nsensor_width_mm = 10\nsensor_height_mm = 7.5\n'
        'image_width_px = 4000\nimage_height_px = 3000\nfocal_mm = [8]\nsource = "own"\n'
    )
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "cfg"))
    assert CameraDatabase.load().get("Field Cam").image_width_px == 4000


def test_dji_enums_in_the_database_and_user_files(db, tmp_path):
    """DJI's Cloud API enumerations: Mavic 3E camera 66 on drone 77/0, Zenmuse P1 50 (sub
    65535) on the Matrice 300/350 RTK; a user file's DJI fields are checked like the rest."""
    from flightplan_gis.camera import DJI_AIRCRAFT, parse_cameras

    assert db.get("DJI Mavic 3 Enterprise").dji_payload == (66, 0)
    assert db.get("DJI Mavic 3 Enterprise").dji_aircraft == ("m3e",)
    assert db.get("DJI Zenmuse P1").dji_payload == (50, 65535)
    assert DJI_AIRCRAFT["m350"][1:] == (89, 0) and DJI_AIRCRAFT["m300"][1:] == (60, 0)
    assert db.get("Canon EOS 6D").dji_payload is None and db.get("DJI Phantom 4 RTK").dji_payload is None
    base = (
        '[[camera]]\nname = "X"\nsensor_width_mm = 13.2\nsensor_height_mm = 8.8\nimage_width_px = 5472\n'
        'image_height_px = 3648\nfocal_mm = [8.8]\nsource = "t"\n'
    )
    assert parse_cameras(base + 'dji_payload = [42, 0]\ndji_aircraft = ["m300"]\n', "f")[0].dji_aircraft == ("m300",)
    for bad, word in (
        ("dji_payload = [42, 0]\n", "together"),
        ('dji_payload = [42]\ndji_aircraft = ["m300"]\n', "dji_payload"),
        ('dji_payload = [42, 0]\ndji_aircraft = ["m2e"]\n', "m2e"),
    ):
        with pytest.raises(CameraError, match=word):
            parse_cameras(base + bad, "f")

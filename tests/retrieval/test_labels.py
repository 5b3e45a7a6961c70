"""Labels from file names and from CSV files."""

import pytest

from specgeo.retrieval.labels import label_from_name, labels_for


@pytest.mark.parametrize("name, label", [("cat_3.off", "cat"), ("tr_reg_012.off", "tr_reg"),
                                         ("wolf0.off", "wolf"), ("cat10.off", "cat"),
                                         ("camel-gallop-01.off", "camel-gallop"),
                                         ("horse.off", "horse"), ("sub/ant_x_2.obj", "ant_x"),
                                         ("42.off", "42"), ("capsule_null0-0.off", "capsule")])
def test_default_rule(name, label):
    assert label_from_name(name) == label


def test_csv(tmp_path):
    f = tmp_path / "labels.csv"
    f.write_text("file,label,category\na/x.off,one,null\ny.off,two,noise\nz,three,holes\n")
    names = ["a/x.off", "b/y.off", "z.ply"]          # by relative path, file name, stem
    assert labels_for(names, f) == ["one", "two", "three"]
    assert labels_for(names, f, field="category") == ["null", "noise", "holes"]
    with pytest.raises(ValueError, match="no row"):
        labels_for(["w.off"], f)
    with pytest.raises(ValueError, match="no column"):
        labels_for(names, f, field="pose")
    bad = tmp_path / "bad.csv"
    bad.write_text("name,class\nx,1\n")
    with pytest.raises(ValueError, match="'file' and 'label'"):
        labels_for(names, bad)



def test_new_files_get_the_umask_mode_and_replaced_files_keep_theirs(tmp_path):
    import os
    import stat

    from plgafit.atomic import write_text_atomic

    umask = os.umask(0o022)
    os.umask(umask)
    new = write_text_atomic(tmp_path / "new.txt", "x")
    # as open() would make it, not mkstemp's private 0600
    assert stat.S_IMODE(new.stat().st_mode) == 0o666 & ~umask
    old = tmp_path / "old.txt"
    old.write_text("a")
    old.chmod(0o640)
    write_text_atomic(old, "b")
    assert stat.S_IMODE(old.stat().st_mode) == 0o640 and old.read_text() == "b"

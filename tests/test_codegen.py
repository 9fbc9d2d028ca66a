from envs.creature import codegen


def test_committed_generated_code_matches_a_fresh_regeneration():
    committed = codegen.GENERATED.read_text()
    fresh = codegen.generate()
    assert fresh == committed, "run `make regen` (python -m envs.creature.codegen) and commit"


def test_generated_header_says_how_to_regenerate():
    head = codegen.GENERATED.read_text().splitlines()[:6]
    assert any("python -m envs.creature.codegen" in line for line in head)


def test_check_mode_reports_up_to_date(capsys):
    assert codegen.main(["--check"]) == 0
    assert "up to date" in capsys.readouterr().out

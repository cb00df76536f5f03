"""report.html: self-contained (no network resource), headline first, figures embedded, tables cut short."""
import base64
import html
import json
import os
import re
import stat

import numpy as np
import pandas as pd
import pytest

from studies import html_report
from studies.cli.main import main
from studies.figures import figure, save


@pytest.fixture
def run_folder(tmp_path):
    fig, ax = figure()
    ax.plot([0, 1], [0, 1])
    save(fig, tmp_path / "line.png")
    pd.DataFrame({"x": np.arange(40.0), "name": ["<b>bold</b>"] * 40}).to_csv(tmp_path / "long.csv", index=False)
    (tmp_path / "summary.json").write_text(json.dumps({"k": {"a": 1.23456789, "b": [1, 2]}, "ok": True}))
    return tmp_path


def test_page_is_self_contained_and_ordered(run_folder):
    page = html_report.write(run_folder, "A study", "K agrees within 2 %", status="ok", warnings=["small budget"],
                             run=html_report.RunBlock(inputs={"n": 8}, seed=3)).read_text()
    # nothing fetched from outside: no http(s) URL in any src/href, no script
    assert not re.search(r'(src|href)="(?!data:)', page) and "<script" not in page
    order = [page.index(s) for s in ("K agrees within 2 %", "small budget", "line.png", "long.csv", "input: n")]
    assert order == sorted(order)  # headline, warnings, figures, tables, run
    png = re.search(r'src="data:image/png;base64,([^"]+)"', page).group(1)
    assert base64.b64decode(png) == (run_folder / "line.png").read_bytes()  # the figure itself, embedded
    assert "first 25 of 40 rows" in page and page.count("&lt;b&gt;bold&lt;/b&gt;") == 25  # escaped, cut at 25
    assert "<td>1.235</td>" in page.replace(' class="text"', "")  # summary.json value, 4 significant digits
    umask = os.umask(0)
    os.umask(umask)
    # the run-up and cage-FE studies once wrote through mkstemp (0600); every writer now honours the umask
    assert {stat.S_IMODE((run_folder / n).stat().st_mode) for n in ("report.html", "line.png")} == {0o666 & ~umask}
    meta = json.loads((run_folder / "report.json").read_text())
    assert meta["seed"] == 3 and meta["figures"] == ["line.png"] and meta["version"].startswith("0.")


def test_bad_arguments_are_named(run_folder, tmp_path):
    with pytest.raises(ValueError, match="status = 'great'"):
        html_report.write(run_folder, "t", "h", status="great")
    with pytest.raises(ValueError, match="no such folder"):
        html_report.write(tmp_path / "nowhere", "t", "h")
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["report", str(empty)]) == 2  # no report.json: a clean error, exit 2


def test_index_links_each_run_relative_to_the_page(run_folder, tmp_path):
    html_report.write(run_folder, "A study", "headline one")
    out = tmp_path / "site" / "index.html"
    page = html_report.write_index([run_folder], out).read_text()
    assert 'href="../report.html"' in page and "headline one" in page and "data:image/png;base64," in page


def test_markdown_is_rendered_and_values_are_written_by_meaning(tmp_path):
    (tmp_path / "summary.md").write_text("# Diagnosis\n\n**Verdict: explained.**\n\n| a | b |\n|---|---|\n| 1 | 2 |\n\n"
                                         "- one <script>\n- two\n")
    ladder = [{"effects": [], "rmse_rel_damping": 0.1619455431957785, "lack_of_fit_p": 2.218546056489954e-140,
               "chi2_per_dof": 39.963544155415235, "beyond": {}, "reason": None},
              {"effects": ["end_seals"], "rmse_rel_damping": 0.020437249288128928, "lack_of_fit_p": 0.16432262307971,
               "chi2_per_dof": 1.0442742977491692, "beyond": {}, "reason": None,
               "params": {"K_o": 1.4870355426367635e-20, "K_q": 278155.34990338475}}]
    contents = html_report.Contents(frames=html_report.records({"ladder": ladder}))
    page = html_report.write(tmp_path, "t", "h", contents=contents).read_text()
    body = page[page.index("<body>"):]
    # Markdown as HTML: no raw table rule, no bold stars; HTML in the text shown, not obeyed
    assert "<strong>Verdict: explained.</strong>" in body and "<td>1</td>" in body and "|---|" not in body
    assert "**" not in body and "<li>one &lt;script&gt;</li>" in body and "<pre>" not in body
    cells = [html.unescape(c) for c in re.findall(r"<td[^>]*>([^<]*)</td>", body)]
    assert not {"[]", "{}", "nan", "None", "null", "NaN"} & set(cells)
    # 4 significant digits, p-values floored, relative errors in %, names and parameters in words
    assert {"39.96", "1.044", "< 0.001", "0.16", "16.2 %", "2.04 %", "end_seals",
            "K_o = 1.487e-20, K_q = 278200"} <= set(cells)
    assert "RMSE of C (%)" in body and "lack-of-fit p" in body
    assert ">beyond<" not in body and ">reason<" not in body  # columns with no value are left out


def test_run_block_states_command_inputs_seed_and_configuration(tmp_path):
    from physics.numerics.configuration import Configuration

    data = tmp_path / "m.csv"
    data.write_text("a,b\n1,2\n")
    out = tmp_path / "run"
    out.mkdir()
    with html_report.invoked_as(["diagnose", str(data), "-o", str(out)]):
        html_report.write(out, "t", "h", run=html_report.RunBlock(files=[data], inputs={"model": "support"}))
    meta = json.loads((out / "report.json").read_text())
    digest = "492d5ea496056f1a6a6592241032fab764c321596317930b4fa0e1e8bc3b7470"  # sha256 of "a,b\n1,2\n"
    assert meta["input_files"] == {str(data): {"path": str(data.resolve()), "sha256": digest}}
    assert meta["seed"] == 0 and meta["command"] == f"twinrig diagnose {data} -o {out}"
    assert meta["configuration"]["source"] == "reference configuration"
    page = (out / "report.html").read_text()
    assert digest in page and "reference configuration" in page and "<th>seed</th><td>0</td>" in page
    with pytest.raises(ValueError, match="seed = None"):
        html_report.write(out, "t", "h", run=html_report.RunBlock(seed=None))
    conf = Configuration.of_text("my_support.toml", "[sfd]\nc = 1.6e-4\n", from_reference=("sfd.R", "sfd.L"))
    html_report.write(out, "t", "h", run=html_report.RunBlock(configuration=conf))
    page = (out / "report.html").read_text()
    assert f"my_support.toml (SHA-256 {conf.sha256})" in page and "sfd.R, sfd.L" in page


def test_index_tells_runs_apart_and_states_their_seed(tmp_path):
    one, two = tmp_path / "one", tmp_path / "two"
    one.mkdir(), two.mkdir()
    html_report.write(one, "Hidden-effect study", "verdict: explained", truth="end_seals (seal_fraction = 0.003)")
    html_report.write(two, "Diagnosis", "verdict: explained", run=html_report.RunBlock(seed=4))
    page = html_report.write_index([one, two], tmp_path / "index.html").read_text()
    assert "hidden truth: end_seals (seal_fraction = 0.003)" in page and "None" not in page
    assert "<td>0</td>" in page and "<td>4</td>" in page

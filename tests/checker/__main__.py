"""python -m checker check MODEL.toml design.json
   python -m checker certify MODEL.toml design.json [--lambda L] [--alpha A]
       (certify_gains with the gains of design.json, on MODEL.toml, with the checker's own SDP)
Prints the verdict and every item; exit status 0 if certified, 1 if not, 2 on a usage error."""
import argparse
import json
import sys

from . import certify_gains, check


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m checker")
    sub = ap.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("check", help="check a design.json against its model file")
    c.add_argument("model")
    c.add_argument("design")
    g = sub.add_parser("certify", help="search a certificate of design.json's gains on a model")
    g.add_argument("model")
    g.add_argument("design")
    g.add_argument("--lambda", dest="lam", type=float)
    g.add_argument("--alpha", type=float)
    a = ap.parse_args(argv)
    if a.cmd == "check":
        res = check(a.model, a.design)
        print(res)
        if res.reported is not None and bool(res.reported) != res.passed:
            print(f"DISAGREEMENT: design.json says passed = {res.reported}, the checker {res.passed}")
    else:
        with open(a.design) as fh:
            d = json.load(fh)
        gains = d["gains"]
        lam = a.lam if a.lam is not None else d["report"]["certificate"]["lambda"]
        alpha = a.alpha if a.alpha is not None else gains["alpha"]
        res = certify_gains(a.model, gains["g1"], gains["g2"], gains["k"], alpha, lam)
        print(res)
    return 0 if res.passed else 1


if __name__ == "__main__":
    sys.exit(main())

"""Long computations release the GIL: while a pulse runs in one Python
thread, the main thread keeps running Python code; two pulses and two
spectra computed in parallel threads equal the serial ones to the bit."""

import threading

from common import SMALL_CASE, Checks, require

gw, np = require("grainwave", "numpy")


def main():
    t = Checks()
    text = open(SMALL_CASE).read().replace("duration_s = 3e-4", "duration_s = 3e-3")
    case = gw.parse_case(text, "threads")
    prep = gw.prepare_packing(case)
    serial = gw.run_pulse(case, prep)

    results = {}
    def pulse(key):
        results[key] = gw.run_pulse(case, prep)
    worker = threading.Thread(target=pulse, args=("a",))
    worker.start()
    ticks = 0
    while worker.is_alive():
        ticks += 1
    worker.join()
    print("main thread ran %d loop iterations during the pulse (%.2f s)" % (ticks, results["a"].seconds))
    t.check(ticks > 1000, "the main thread ran while run_pulse integrated (%d iterations)" % ticks)

    threads = [threading.Thread(target=pulse, args=(k,)) for k in ("b", "c")]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    for k in ("a", "b", "c"):
        t.check(np.array_equal(results[k].sigma_zz, serial.sigma_zz), "pulse in thread %s equals the serial one" % k)

    system = gw.ModesSystem(case, prep)
    reference = system.spectra()
    spectra = {}
    def spec(key):
        spectra[key] = system.spectra()
    threads = [threading.Thread(target=spec, args=(k,)) for k in ("x", "y")]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    for k in ("x", "y"):
        t.check(np.array_equal(spectra[k].dos, reference.dos) and np.array_equal(spectra[k].S_P, reference.S_P),
                "spectra in thread %s equal the serial ones" % k)
    t.finish()


if __name__ == "__main__":
    main()

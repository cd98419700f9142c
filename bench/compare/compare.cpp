// compare N CHUNK CHUNKS: runs the bench's gas with two builds of the engine (A and B, see
// compare.sh) in one process, alternating every CHUNK collisions, and prints B's speed over A's.
// Both builds then see the same host: on a shared machine the rate of one build varies by
// +-15 % from one minute to the next, which no two separate runs can tell from a change.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <vector>

#define DECLARE_SIDE(T)                                                                                                \
    void* makeGas_##T(int);                                                                                            \
    double runGas_##T(void*, double);                                                                                  \
    double digestGas_##T(void*);                                                                                       \
    void freeGas_##T(void*);
DECLARE_SIDE(A)
DECLARE_SIDE(B)

int main(int argc, char** argv) {
    if (argc < 4) {
        std::fprintf(stderr, "usage: %s N CHUNK_COLLISIONS CHUNKS\n", argv[0]);
        return 2;
    }
    const int n = std::atoi(argv[1]);
    const double chunk = std::atof(argv[2]);
    const int chunks = std::atoi(argv[3]);
    void* a = makeGas_A(n);
    void* b = makeGas_B(n);
    runGas_A(a, 10.0 * n);  // warm-up, as in grainreel bench: forget the lattice
    runGas_B(b, 10.0 * n);
    double secondsA = 0.0, secondsB = 0.0;
    std::vector<double> ratios;
    for (int k = 0; k < chunks; ++k) {
        // Alternate which goes first, so neither always follows the other's cache footprint.
        double ta, tb;
        if (k % 2 == 0) {
            ta = runGas_A(a, chunk);
            tb = runGas_B(b, chunk);
        } else {
            tb = runGas_B(b, chunk);
            ta = runGas_A(a, chunk);
        }
        secondsA += ta;
        secondsB += tb;
        ratios.push_back(ta / tb);
    }
    std::sort(ratios.begin(), ratios.end());
    const double total = chunk * chunks;
    std::printf("N = %d: A %.4g, B %.4g collisions/s; B/A %.4f overall, median %.4f of %d chunks [%.3f, %.3f]\n", n,
                total / secondsA, total / secondsB, secondsA / secondsB, ratios[ratios.size() / 2], chunks,
                ratios.front(), ratios.back());
    if (digestGas_A(a) != digestGas_B(b)) std::printf("  (the two trajectories differ)\n");
    freeGas_A(a);
    freeGas_B(b);
}

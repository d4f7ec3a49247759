# meshlift build. `make` builds the library and the CLI; `make check` runs every test
# (warning checks under gcc and clang, unit tests and CLI tests under ASan+UBSan);
# `make demo` encodes a generated animation and prints its size and error.

CC      ?= cc
OPT     ?= -O2
WARN    := -std=c99 -Wall -Wextra -pedantic
CFLAGS  ?= $(OPT) -g
LIB_CFLAGS := $(WARN) -Ilib/include $(CFLAGS)
# The CLI uses POSIX (directories, isatty, rename).
CLI_CFLAGS := $(WARN) -D_POSIX_C_SOURCE=200809L -Ilib/include -Icli $(CFLAGS)
LDLIBS  := -lz -lm
# The glTF import/export (cli/gltf_*.cpp) is C++11 on tinygltf (Debian's
# libtinygltf-dev, a shared library); everything that links the CLI's objects links
# it and the C++ runtime.
CXX     ?= g++
CXXWARN := -std=c++11 -Wall -Wextra
CLI_CXXFLAGS := $(CXXWARN) -isystem /usr/include/stb -Ilib/include -Icli $(CFLAGS)
GLTF_LIBS := -ltinygltf -lstdc++

B ?= build

LIB_SRC := $(wildcard lib/src/*.c)
CLI_SRC := $(wildcard cli/*.c)
CLI_CXX_SRC := $(wildcard cli/*.cpp)
TEST_SRC := $(wildcard tests/test_*.c)
TEST_CXX_SRC := $(wildcard tests/test_*.cpp)
TOOL_SRC := $(wildcard tools/*.c)
BENCH_SRC := $(wildcard bench/*.c)

LIB_OBJ := $(LIB_SRC:%.c=$(B)/%.o)
CLI_OBJ := $(CLI_SRC:%.c=$(B)/%.o) $(CLI_CXX_SRC:%.cpp=$(B)/%.o)
TEST_BIN := $(TEST_SRC:tests/%.c=$(B)/tests/%) $(TEST_CXX_SRC:tests/%.cpp=$(B)/tests/%)
TOOL_BIN := $(TOOL_SRC:tools/%.c=$(B)/tools/%)
BENCH_BIN := $(BENCH_SRC:bench/%.c=$(B)/bench/%)

.PHONY: all lib cli tests tools check check-warnings check-exact demo clean setup bench
all: $(B)/libmeshlift.a $(B)/meshlift $(TOOL_BIN) $(BENCH_BIN)

$(B)/lib/%.o: lib/%.c $(wildcard lib/include/*.h lib/src/*.h)
	@mkdir -p $(dir $@)
	$(CC) $(LIB_CFLAGS) -c $< -o $@

$(B)/libmeshlift.a: $(LIB_OBJ)
	@rm -f $@
	ar rcs $@ $^

$(B)/cli/%.o: cli/%.c $(wildcard cli/*.h lib/include/*.h)
	@mkdir -p $(dir $@)
	$(CC) $(CLI_CFLAGS) -c $< -o $@

$(B)/cli/%.o: cli/%.cpp $(wildcard cli/*.h lib/include/*.h)
	@mkdir -p $(dir $@)
	$(CXX) $(CLI_CXXFLAGS) -c $< -o $@

$(B)/meshlift: $(CLI_OBJ) $(B)/libmeshlift.a
	$(CXX) $(CFLAGS) -o $@ $(CLI_OBJ) $(B)/libmeshlift.a $(LDLIBS) $(GLTF_LIBS)

# Tests may use the library's internal headers and the CLI's I/O modules, and the
# helpers of tests/*.h (each a dependency: a helper changed rebuilds its tests).
$(B)/tests/%: tests/%.c $(wildcard tests/*.h) $(B)/libmeshlift.a $(filter-out $(B)/cli/main.o,$(CLI_OBJ))
	@mkdir -p $(dir $@)
	$(CC) $(CLI_CFLAGS) -Ilib/src -Itests -o $@ $< $(filter-out $(B)/cli/main.o,$(CLI_OBJ)) $(B)/libmeshlift.a $(LDLIBS) $(GLTF_LIBS)

# The mesh shared across threads (tests/test_mesh_threads.c) needs POSIX threads.
%/tests/test_mesh_threads: LDLIBS += -pthread

# C++ tests (the glTF import/export): the same, compiled as C++11.
$(B)/tests/%: tests/%.cpp $(wildcard tests/*.h) $(B)/libmeshlift.a $(filter-out $(B)/cli/main.o,$(CLI_OBJ))
	@mkdir -p $(dir $@)
	$(CXX) $(CLI_CXXFLAGS) -Ilib/src -Itests -o $@ $< $(filter-out $(B)/cli/main.o,$(CLI_OBJ)) $(B)/libmeshlift.a $(LDLIBS) $(GLTF_LIBS)

$(B)/tools/%: tools/%.c $(B)/libmeshlift.a
	@mkdir -p $(dir $@)
	$(CC) $(CLI_CFLAGS) -Ilib/src -o $@ $< $(B)/libmeshlift.a $(LDLIBS)

# Benchmark programs use the CLI's readers and metrics.
$(B)/bench/%: bench/%.c $(B)/libmeshlift.a $(filter-out $(B)/cli/main.o,$(CLI_OBJ))
	@mkdir -p $(dir $@)
	$(CC) $(CLI_CFLAGS) -Ilib/src -o $@ $< $(filter-out $(B)/cli/main.o,$(CLI_OBJ)) $(B)/libmeshlift.a $(LDLIBS) $(GLTF_LIBS)

tests: $(TEST_BIN)
tools: $(TOOL_BIN)

SAN := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer

# Every warning is an error here, under both compilers, for the library and the CLI.
check-warnings:
	@for cc in gcc clang; do \
	  if command -v $$cc >/dev/null; then \
	    echo "warnings: $$cc"; \
	    for f in $(LIB_SRC); do $$cc $(WARN) -Werror -Ilib/include -O2 -fsyntax-only $$f || exit 1; done; \
	    for f in $(CLI_SRC); do $$cc $(WARN) -Werror -D_POSIX_C_SOURCE=200809L -Ilib/include -Icli -O2 -fsyntax-only $$f || exit 1; done; \
	    cxx=g++; [ $$cc = clang ] && cxx=clang++; \
	    for f in $(CLI_CXX_SRC) $(TEST_CXX_SRC); do $$cxx $(CXXWARN) -Werror -isystem /usr/include/stb -Ilib/include -Icli -Ilib/src -Itests -O2 -fsyntax-only $$f || exit 1; done; \
	  else echo "check-warnings: $$cc not installed (run tools/setup.sh)"; exit 1; fi; \
	done

# Installs the Debian packages the build needs (no-op when present).
setup:
	@sh tools/setup.sh

# Bit-exact decoding across compilers and optimisation levels: the conformance
# vectors must decode (and re-encode) identically with gcc -O0 and clang -O3.
check-exact:
	@mkdir -p build/exact
	@for v in "gcc -O0" "clang -O3" "gcc -O3 -march=native"; do \
	  echo "exact: $$v"; \
	  $$v -std=c99 -Ilib/include -Ilib/src -Itests tests/test_vectors.c $(LIB_SRC) $(LDLIBS) -o build/exact/test_vectors || exit 1; \
	  build/exact/test_vectors || exit 1; \
	done
	@# the basis reconstruction's other kernels: plain C (both forms), and no processor dispatch
	@for d in ML_BASIS_PLAIN ML_F16_PLAIN ML_BASIS_NO_DISPATCH; do \
	  echo "exact: gcc -O2 -D$$d"; \
	  gcc -O2 -D$$d -std=c99 -Ilib/include -Ilib/src -Itests tests/test_vectors.c $(LIB_SRC) $(LDLIBS) -o build/exact/test_vectors_$$d || exit 1; \
	  build/exact/test_vectors_$$d || exit 1; \
	  gcc -O2 -D$$d -std=c99 -Ilib/include -Ilib/src -Itests tests/test_basis.c $(LIB_SRC) $(LDLIBS) -o build/exact/test_basis_$$d || exit 1; \
	  build/exact/test_basis_$$d > /dev/null || exit 1; \
	done
	@# the decoder's undo of the spatial prediction without SSE2
	@echo "exact: gcc -O2 -DML_PLAN_PLAIN"
	@gcc -O2 -DML_PLAN_PLAIN -std=c99 -Ilib/include -Ilib/src -Itests tests/test_vectors.c $(LIB_SRC) $(LDLIBS) -o build/exact/test_vectors_plan_plain
	@build/exact/test_vectors_plan_plain
	@gcc -O2 -DML_PLAN_PLAIN -std=c99 -Ilib/include -Ilib/src -Itests tests/test_predict_plan.c $(LIB_SRC) $(LDLIBS) -o build/exact/test_predict_plan_plain
	@build/exact/test_predict_plan_plain
	@# the permutation decoder's recent-vertex search without SSE2
	@echo "exact: gcc -O2 -DML_PERM_PLAIN"
	@gcc -O2 -DML_PERM_PLAIN -std=c99 -Ilib/include -Ilib/src -Itests tests/test_vectors.c $(LIB_SRC) $(LDLIBS) -o build/exact/test_vectors_perm_plain
	@build/exact/test_vectors_perm_plain

check: setup
	$(MAKE) check-warnings
	$(MAKE) check-exact
	$(MAKE) B=build/san CFLAGS="-O1 -g $(SAN)" tests all
	@set -e; pass=0; fail=0; \
	for t in $(TEST_SRC:tests/%.c=build/san/tests/%) $(TEST_CXX_SRC:tests/%.cpp=build/san/tests/%); do \
	  if $$t; then pass=$$((pass+1)); else echo "FAILED: $$t"; fail=$$((fail+1)); fi; \
	done; \
	if clang -std=c99 -O1 -g -fsanitize=thread -D_POSIX_C_SOURCE=200809L -Ilib/include -Ilib/src -Itests tests/test_mesh_threads.c $(LIB_SRC) $(LDLIBS) -pthread -o build/san/test_mesh_threads_tsan && \
	   setarch $$(uname -m) -R build/san/test_mesh_threads_tsan; then pass=$$((pass+1)); else echo "FAILED: tests/test_mesh_threads.c under ThreadSanitizer"; fail=$$((fail+1)); fi; \
	for x in stream_roundtrip loop_player clip_library; do \
	  if $(CC) $(WARN) -Werror -O1 -g $(SAN) -Ilib/include examples/$$x.c $(patsubst %.c,build/san/%.o,$(LIB_SRC)) $(LDLIBS) -o build/san/$$x && build/san/$$x; then pass=$$((pass+1)); else echo "FAILED: examples/$$x.c"; fail=$$((fail+1)); fi; \
	done; \
	if python3 spec/reference_decoder.py --check-vectors spec/vectors; then pass=$$((pass+1)); else echo "FAILED: spec/reference_decoder.py"; fail=$$((fail+1)); fi; \
	if python3 spec/reference_decoder.py --check-invalid tests/vectors/invalid; then pass=$$((pass+1)); else echo "FAILED: spec/reference_decoder.py --check-invalid"; fail=$$((fail+1)); fi; \
	if sh tests/cli_test.sh build/san/meshlift build/san/tools/mlgen; then pass=$$((pass+1)); else echo "FAILED: tests/cli_test.sh"; fail=$$((fail+1)); fi; \
	echo "$$pass passed, $$fail failed"; test $$fail -eq 0

# Fuzzing (not part of check): each fuzz/fuzz_*.c harness is built with libFuzzer,
# ASan and UBSan (clang; Debian's libclang-rt-14-dev) and run for FUZZ_SECONDS
# seconds on a copy of its seed corpus (fuzz/corpus/NAME) under build/fuzz/corpus.
# A crash, leak, timeout or out-of-memory fails the target and leaves the input in
# build/fuzz/crash-NAME-*. The command line's input readers (fuzz_obj, fuzz_pc2,
# fuzz_gltf) run with a 64 MB malloc limit: no input of 20000 bytes needs more. `make check`
# replays every committed corpus file through the same harnesses without a fuzzing
# engine (tests/test_fuzz_replay.c).
FUZZ_SECONDS ?= 60
FUZZ_CC ?= clang
FUZZ_B := build/fuzz
FUZZ_NAMES := $(patsubst fuzz/fuzz_%.c,%,$(wildcard fuzz/fuzz_*.c))
FUZZ_CFLAGS := -std=c99 -g -O1 -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=all -Ilib/include -Ilib/src
FUZZ_LIB_OBJ := $(LIB_SRC:lib/src/%.c=$(FUZZ_B)/lib/%.o)
FUZZ_FLAGS ?= -timeout=10 -rss_limit_mb=2048 -max_len=20000

$(FUZZ_B)/lib/%.o: lib/src/%.c $(wildcard lib/include/*.h lib/src/*.h)
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(FUZZ_CFLAGS) -fsanitize=fuzzer-no-link -c $< -o $@

# The harnesses of the command line's input readers link those readers too (the
# glTF import, C++ on Debian's tinygltf, compiled with clang++ and the same
# sanitizers; tinygltf itself is not instrumented).
FUZZ_CXX ?= clang++
FUZZ_CLI_SRC_obj := cli/obj.c cli/line_reader.c cli/cli_common.c
FUZZ_CLI_SRC_pc2 := cli/pc2.c cli/cli_common.c
FUZZ_CLI_FLAGS := -D_POSIX_C_SOURCE=200809L -Icli

$(FUZZ_B)/cli/%.o: cli/%.cpp $(wildcard cli/*.h)
	@mkdir -p $(dir $@)
	$(FUZZ_CXX) -std=c++11 -g -O1 -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=all \
	  -fsanitize=fuzzer-no-link -isystem /usr/include/stb -Ilib/include -Icli -c $< -o $@

# (linked by clang++: UBSan's C++ checks need its C++ runtime)
FUZZ_GLTF_OBJ := $(FUZZ_B)/fuzz_gltf.o $(FUZZ_B)/cli/cli_common.o $(FUZZ_B)/cli/gltf_import.o $(FUZZ_B)/cli/gltf_chunks.o
$(FUZZ_B)/fuzz_gltf.o: fuzz/fuzz_gltf.c fuzz/fuzz_common.h cli/gltf_io.h
	$(FUZZ_CC) $(FUZZ_CFLAGS) $(FUZZ_CLI_FLAGS) -fsanitize=fuzzer-no-link -c $< -o $@
$(FUZZ_B)/cli/cli_common.o: cli/cli_common.c cli/cli_common.h
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(FUZZ_CFLAGS) $(FUZZ_CLI_FLAGS) -fsanitize=fuzzer-no-link -c $< -o $@
$(FUZZ_B)/fuzz_gltf: $(FUZZ_GLTF_OBJ) $(FUZZ_LIB_OBJ)
	$(FUZZ_CXX) -g -fsanitize=address,undefined,fuzzer $(FUZZ_GLTF_OBJ) $(FUZZ_LIB_OBJ) -ltinygltf $(LDLIBS) -o $@

$(FUZZ_B)/fuzz_%: fuzz/fuzz_%.c fuzz/fuzz_common.h fuzz/fuzz_mesh.h $(FUZZ_LIB_OBJ) $(wildcard cli/*.c cli/*.h)
	$(FUZZ_CC) $(FUZZ_CFLAGS) $(FUZZ_CLI_FLAGS) -fsanitize=fuzzer $< $(FUZZ_CLI_SRC_$*) $(FUZZ_LIB_OBJ) $(LDLIBS) -o $@

$(B)/tests/test_fuzz_replay: $(wildcard fuzz/*.c fuzz/*.h)
# (kept between builds: make would otherwise delete them as intermediate files)
.SECONDARY: $(FUZZ_LIB_OBJ) $(FUZZ_GLTF_OBJ)

.PHONY: fuzz fuzz-build
fuzz-build: $(FUZZ_NAMES:%=$(FUZZ_B)/fuzz_%)

fuzz: setup
	$(MAKE) fuzz-build
	@set -e; for t in $(FUZZ_NAMES); do \
	  mkdir -p $(FUZZ_B)/corpus/$$t; \
	  echo "fuzz: $$t for $(FUZZ_SECONDS) s"; \
	  if ! $(FUZZ_B)/fuzz_$$t -max_total_time=$(FUZZ_SECONDS) -dict=fuzz/meshlift.dict $(FUZZ_FLAGS) \
	       $$(case $$t in obj|pc2|gltf) echo -malloc_limit_mb=64;; esac) \
	       -print_final_stats=1 -artifact_prefix=$(FUZZ_B)/crash-$$t- \
	       $(FUZZ_B)/corpus/$$t fuzz/corpus/$$t > $(FUZZ_B)/$$t.log 2>&1; then \
	    tail -60 $(FUZZ_B)/$$t.log; echo "fuzz: $$t FAILED (log $(FUZZ_B)/$$t.log)"; exit 1; fi; \
	  grep -E '^#[0-9]+' $(FUZZ_B)/$$t.log | tail -1; \
	  grep -E '^stat::number_of_executed_units' $(FUZZ_B)/$$t.log; \
	done

# Line and region coverage of the library by the fuzz corpora (committed seeds and
# whatever `make fuzz` kept under build/fuzz/corpus): each harness with a plain main
# (fuzz/standalone_main.c) and clang's source-based coverage, then llvm-cov's report.
# (the glTF harness is left out: C++, and its code is the command line's, not the library's)
FUZZ_COV_NAMES := $(filter-out gltf,$(FUZZ_NAMES))
.PHONY: fuzz-coverage
fuzz-coverage:
	@mkdir -p $(FUZZ_B)/cov
	@rm -f $(FUZZ_B)/cov/*.profraw
	@set -e; for t in $(FUZZ_COV_NAMES); do \
	  $(FUZZ_CC) -std=c99 -O1 -fprofile-instr-generate -fcoverage-mapping -Ilib/include -Ilib/src $(FUZZ_CLI_FLAGS) \
	    fuzz/fuzz_$$t.c fuzz/standalone_main.c $$(case $$t in obj) echo $(FUZZ_CLI_SRC_obj);; pc2) echo $(FUZZ_CLI_SRC_pc2);; esac) \
	    $(LIB_SRC) $(LDLIBS) -o $(FUZZ_B)/cov/$$t; \
	  find fuzz/corpus/$$t $(FUZZ_B)/corpus/$$t -type f 2>/dev/null | \
	    LLVM_PROFILE_FILE=$(FUZZ_B)/cov/$$t-%p.profraw xargs -r -n 200 $(FUZZ_B)/cov/$$t; \
	  llvm-profdata merge -sparse $(FUZZ_B)/cov/$$t-*.profraw -o $(FUZZ_B)/cov/$$t.profdata; \
	  echo "fuzz-coverage: $$t"; \
	  llvm-cov report $(FUZZ_B)/cov/$$t -instr-profile=$(FUZZ_B)/cov/$$t.profdata \
	    $$(case $$t in obj) echo $(FUZZ_CLI_SRC_obj);; pc2) echo $(FUZZ_CLI_SRC_pc2);; *) echo $(LIB_SRC);; esac) | tail -1; \
	done; \
	llvm-profdata merge -sparse $(FUZZ_B)/cov/*-*.profraw -o $(FUZZ_B)/cov/all.profdata; \
	echo "fuzz-coverage: all harnesses, per file"; \
	llvm-cov report $(FUZZ_B)/cov/decode $(patsubst %,-object %,$(filter-out $(FUZZ_B)/cov/decode,$(FUZZ_COV_NAMES:%=$(FUZZ_B)/cov/%))) \
	  -instr-profile=$(FUZZ_B)/cov/all.profdata $(LIB_SRC)

demo: setup
	$(MAKE) all
	sh tools/demo.sh $(B)

# Rate-distortion and speed against peer codecs (not part of check). DATA is the
# folder of sequences (default ../shared/data); see bench/README.md.
DATA ?= ../shared/data
bench: setup
	$(MAKE) all
	sh bench/run.sh "$(DATA)" $(B)

clean:
	rm -rf build

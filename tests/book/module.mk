# tests/book: HIL tests of the book's interaction controllers (docs/modes.md section 10): each case
# runs one hil/scenarios/book/*.toml session (loopback, lockstep, a few simulated seconds) and
# asserts the book's property under the scenario's condition (tests/book/book_hil.py).
BOOK_HIL_OUT := $(BUILD)/book-hil
.PHONY: test-book-hil
test-book-hil: $(BUILD)/bin/scara-sil | deps
	@mkdir -p $(BUILD)/junit
	PYTHONPATH=$(CURDIR) $(PY) tests/book/book_hil.py --build $(BUILD) --out $(BOOK_HIL_OUT) \
	  --junit $(BUILD)/junit/book-hil.xml
TEST_TARGETS += test-book-hil

# GitHub Actions: the mechanism's regression cases on every push and pull request.
# Copy to .github/workflows/regress.yml. `wec regress` exits 1 when a figure or a signal
# drifted (2 for a case it cannot read); the JUnit XML is published as a check either way,
# and the report with the overlay plots of the drifted signals is kept as an artifact.
name: regress

on:
  push:
  pull_request:

permissions:
  contents: read
  checks: write          # the JUnit check run
  pull-requests: write   # its comment on pull requests

jobs:
  regress:
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - uses: dtolnay/rust-toolchain@stable
      - uses: Swatinem/rust-cache@v2
      - name: Build wec
        run: cargo build --release -p wec
      - name: Regression cases
        run: ./target/release/wec regress tests/regression --jobs 2 --junit out/regress/junit.xml
      - name: Publish the results
        if: always()
        uses: EnricoMi/publish-unit-test-result-action@v2
        with:
          files: out/regress/junit.xml
      - name: Keep the report and plots
        if: failure()
        uses: actions/upload-artifact@v4
        with:
          name: regress-report
          path: out/regress/

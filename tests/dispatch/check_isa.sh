#!/usr/bin/env bash
# check_isa.sh FILE-or-DIR...: every ELF file given (or in the folders given) holds no
# instruction beyond plain x86-64 (SSE2) outside the sections hilorl_avx2 / hilorl_avx512 that
# the dispatched kernels are linked into (cmake/hilorl_dispatch.cmake). Prints the counts.
# Beyond x86-64 means: VEX / EVEX encoded (mnemonics v*), AVX-512 mask registers (k*), and
# SSE3 / SSSE3 / SSE4 / POPCNT / BMI / LZCNT / MOVBE / F16C. (tzcnt is allowed: GCC emits it as
# rep bsf, which older CPUs run as bsf.)
set -euo pipefail
files=()
for a in "$@"; do
  if [[ -d $a ]]; then
    while IFS= read -r f; do files+=("$f"); done < <(find "$a" -maxdepth 1 -type f -name '*.so*' | sort)
  else
    files+=("$a")
  fi
done
((${#files[@]})) || { echo "no files"; exit 1; }
re='^(v[a-z0-9]+|k(add|and|andn|mov|not|or|ortest|shiftl|shiftr|test|unpck|xnor|xor)[bwdq]|addsubp[sd]|hadd'\
'p[sd]|hsubp[sd]|lddqu|movddup|movs[hl]dup|fisttp[a-z]*|pabs[bwd]|palignr|phadd[a-z]*|phsub[a-z]*|pmaddubsw|'\
'pmulhrsw|pshufb|psign[bwd]|blendv?p[sd]|dpp[sd]|extractps|insertps|movntdqa|mpsadbw|packusdw|pblendvb|pblendw|'\
'pcmpeqq|pextr[bdq]|pinsr[bdq]|phminposuw|pmaxs[bd]|pmaxu[wd]|pmins[bd]|pminu[wd]|pmov[sz]x[a-z]*|pmuldq|pmulld|'\
'ptest|round[ps][sd]|pcmp[ei]str[im]|pcmpgtq|crc32[a-z]*|popcnt|andn|bextr|blsi|blsmsk|blsr|bzhi|mulx|pdep|pext|'\
'rorx|sarx|shlx|shrx|lzcnt|movbe)$'
status=0
for f in "${files[@]}"; do
  read -r outside inside < <(objdump -d --no-show-raw-insn "$f" | awk -v re="$re" '
    /^Disassembly of section / { sec = $4; sub(/:$/, "", sec); next }
    /^ *[0-9a-f]+:\t/ {
      split($0, parts, "\t"); m = parts[2]; sub(/ .*/, "", m)
      if (m ~ /^(rep|repz|repnz|lock|notrack|bnd|data16|addr32|cs|ds)$/) { m = parts[2]; sub(/^[a-z0-9]+ +/, "", m); sub(/ .*/, "", m) }
      if (m ~ re) { if (sec ~ /^hilorl_avx(2|512)$/) inside++; else { outside++; if (shown++ < 5) print "  " sec ": " $0 > "/dev/stderr" } }
    }
    END { print outside + 0, inside + 0 }')
  printf '%-60s outside the kernels: %6d   in hilorl_avx2/avx512: %6d\n' "${f##*/}" "$outside" "$inside"
  ((outside == 0)) || status=1
done
exit $status

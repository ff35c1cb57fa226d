# bash completion for saccadectl (installed as /usr/share/bash-completion/completions/saccadectl)
_saccadectl() {
  local cur prev words cword
  _init_completion || return
  local commands="status search stop pause resume config version results metrics weights snapshot view record base-confirm watch"
  local global="-s --socket --json --timeout --version --help"
  case $prev in
    -s | --socket)
      _filedir
      return
      ;;
    --timeout | -n | --count | --views | --heading | --reason | --set | --every)
      return
      ;;
    --strategy)
      mapfile -t COMPREPLY < <(compgen -W "B0T0K0 B1T0K0 B1T1K0 B1T1K1 B1T1K1D" -- "$cur")
      return
      ;;
  esac
  local i cmd=""
  for ((i = 1; i < cword; i++)); do
    case ${words[i]} in
      -s | --socket | --timeout) ((i++)) ;;
      -*) ;;
      *)
        cmd=${words[i]}
        break
        ;;
    esac
  done
  case $cmd in
    "")
      if [[ $cur == -* ]]; then
        mapfile -t COMPREPLY < <(compgen -W "$global" -- "$cur")
      else
        mapfile -t COMPREPLY < <(compgen -W "$commands" -- "$cur")
      fi
      ;;
    search)
      if [[ $cur == -* ]]; then
        mapfile -t COMPREPLY < <(compgen -W "-n --count --strategy --views --wait $global" -- "$cur")
      else
        _filedir '@(png|PNG|jpg|JPG|jpeg|JPEG|bmp|BMP|tif|tiff|TIF|TIFF|webp|ppm|pgm|exr)'
      fi
      ;;
    snapshot)
      if [[ $cur == -* ]]; then
        mapfile -t COMPREPLY < <(compgen -W "$global" -- "$cur")
      else
        _filedir -d
      fi
      ;;
    view)
      if [[ $cur == -* ]]; then
        mapfile -t COMPREPLY < <(compgen -W "--watch --every --count $global" -- "$cur")
      else
        _filedir -d
      fi
      ;;
    record)
      # record start FILE | record stop
      local sub="" j
      for ((j = i + 1; j < cword; j++)); do
        [[ ${words[j]} != -* ]] && sub=${words[j]} && break
      done
      if [[ -z $sub ]]; then
        mapfile -t COMPREPLY < <(compgen -W "start stop" -- "$cur")
      elif [[ $sub == start && $cur != -* ]]; then
        _filedir bag
      else
        mapfile -t COMPREPLY < <(compgen -W "$global" -- "$cur")
      fi
      ;;
    weights) mapfile -t COMPREPLY < <(compgen -W "--set $global" -- "$cur") ;;
    watch) mapfile -t COMPREPLY < <(compgen -W "--count $global" -- "$cur") ;;
    base-confirm) mapfile -t COMPREPLY < <(compgen -W "--heading --failed --reason $global" -- "$cur") ;;
    *) mapfile -t COMPREPLY < <(compgen -W "$global" -- "$cur") ;;
  esac
}
complete -F _saccadectl saccadectl

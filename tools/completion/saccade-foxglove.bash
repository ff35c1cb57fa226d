# bash completion for saccade-foxglove (installed as /usr/share/bash-completion/completions/saccade-foxglove)
_saccade_foxglove() {
  local cur prev words cword
  _init_completion || return
  case $prev in
    -s | --socket)
      _filedir
      return
      ;;
    --replay)
      _filedir bag
      return
      ;;
    -p | --port | -b | --bind | --speed | --rate)
      return
      ;;
  esac
  mapfile -t COMPREPLY < <(compgen -W "-s --socket -p --port -b --bind --replay --speed --rate --version --help" -- "$cur")
}
complete -F _saccade_foxglove saccade-foxglove
